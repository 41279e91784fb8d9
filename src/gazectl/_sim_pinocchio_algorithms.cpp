// rnea, nonLinearEffects and aba of the simulator module, instantiated once (part 2 of
// sim/pinocchio_instances.hpp).
#define GAZECTL_PINOCCHIO_INSTANTIATE
#define GAZECTL_PINOCCHIO_PART 2
#include "sim/pinocchio_instances.hpp"
