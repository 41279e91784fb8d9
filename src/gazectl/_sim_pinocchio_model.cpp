// The Pinocchio model, its data and crba of the simulator module, instantiated once (part 1 of
// sim/pinocchio_instances.hpp).
#define GAZECTL_PINOCCHIO_INSTANTIATE
#define GAZECTL_PINOCCHIO_PART 1
#include "sim/pinocchio_instances.hpp"
