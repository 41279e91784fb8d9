// gazectl simulator: the Pinocchio templates the plants and models use (sim/tree.hpp's Model and
// Data, and crba, nonLinearEffects, rnea, aba on Eigen::Ref<const VectorXd>, as
// sim/rigid_plant.hpp calls them), compiled once.
//
// Pinocchio is header-only here, and instantiating these (each algorithm over the joint variant)
// was a large part of the simulator module's compile. With GAZECTL_PINOCCHIO_EXTERN defined, this
// header declares them `extern template`: a file that includes it uses the one instantiation of
// src/gazectl/_sim_pinocchio_model.cpp and _sim_pinocchio_algorithms.cpp (which define
// GAZECTL_PINOCCHIO_INSTANTIATE), compiled beside the module's other files. Without either (the C++ tests, an embedding program), nothing changes:
// every file instantiates what it uses, as before.
#pragma once

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <string>

#include "sim/tree.hpp"

#if defined(GAZECTL_PINOCCHIO_INSTANTIATE)
#define GAZECTL_PINOCCHIO_TEMPLATE template
#elif defined(GAZECTL_PINOCCHIO_EXTERN)
#define GAZECTL_PINOCCHIO_TEMPLATE extern template
#endif

// Two parts, so that two files can instantiate them on two cores: 1, the model and its data (built
// once per plant) and crba; 2, rnea, nonLinearEffects and aba. GAZECTL_PINOCCHIO_PART (1 or 2)
// selects the part a file instantiates; extern declarations cover both.
#if defined(GAZECTL_PINOCCHIO_TEMPLATE)
namespace pinocchio {

#if !defined(GAZECTL_PINOCCHIO_INSTANTIATE) || GAZECTL_PINOCCHIO_PART == 1
GAZECTL_PINOCCHIO_TEMPLATE ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::ModelTpl();
GAZECTL_PINOCCHIO_TEMPLATE JointIndex ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::addJoint(
    const JointIndex, const JointModel&, const SE3&, const std::string&, const VectorXs&, const VectorXs&,
    const VectorXs&, const VectorXs&);
GAZECTL_PINOCCHIO_TEMPLATE FrameIndex
ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::addJointFrame(const JointIndex, int);
GAZECTL_PINOCCHIO_TEMPLATE void ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::appendBodyToJoint(
    const JointIndex, const Inertia&, const SE3&);
GAZECTL_PINOCCHIO_TEMPLATE FrameIndex ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::addBodyFrame(
    const std::string&, const JointIndex&, const SE3&, int);
GAZECTL_PINOCCHIO_TEMPLATE FrameIndex
ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::addFrame(const Frame&, const bool);
GAZECTL_PINOCCHIO_TEMPLATE DataTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>::DataTpl(
    const ModelTpl<double, 0, gazectl::sim::HeadJointCollectionTpl>&);

GAZECTL_PINOCCHIO_TEMPLATE const Eigen::MatrixXd&
crba<double, 0, gazectl::sim::HeadJointCollectionTpl, Eigen::Ref<const Eigen::VectorXd>>(
    const gazectl::sim::Model&, gazectl::sim::Data&, const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
    const Convention);
#endif

#if !defined(GAZECTL_PINOCCHIO_INSTANTIATE) || GAZECTL_PINOCCHIO_PART == 2
GAZECTL_PINOCCHIO_TEMPLATE const Eigen::VectorXd&
aba<double, 0, gazectl::sim::HeadJointCollectionTpl, Eigen::Ref<const Eigen::VectorXd>,
    Eigen::Ref<const Eigen::VectorXd>, Eigen::Ref<const Eigen::VectorXd>>(
    const gazectl::sim::Model&, gazectl::sim::Data&, const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&, const Convention);

namespace impl {
GAZECTL_PINOCCHIO_TEMPLATE const Eigen::VectorXd&
rnea<double, 0, gazectl::sim::HeadJointCollectionTpl, Eigen::Ref<const Eigen::VectorXd>,
     Eigen::Ref<const Eigen::VectorXd>, Eigen::Ref<const Eigen::VectorXd>>(
    const gazectl::sim::Model&, gazectl::sim::Data&, const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&);
GAZECTL_PINOCCHIO_TEMPLATE const Eigen::VectorXd&
nonLinearEffects<double, 0, gazectl::sim::HeadJointCollectionTpl, Eigen::Ref<const Eigen::VectorXd>,
                 Eigen::Ref<const Eigen::VectorXd>>(const gazectl::sim::Model&, gazectl::sim::Data&,
                                                    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&,
                                                    const Eigen::MatrixBase<Eigen::Ref<const Eigen::VectorXd>>&);
}  // namespace impl
#endif

}  // namespace pinocchio
#undef GAZECTL_PINOCCHIO_TEMPLATE
#endif
