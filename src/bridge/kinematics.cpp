#include "bridge.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

namespace dynmanip {

casadi::Function frame_kinematics(
  const ModelSX & model, pinocchio::FrameIndex frame, const casadi::SX & p) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  casadi::SX v = casadi::SX::sym("v", model.nv);
  const VectorSX qe = to_eigen(q);
  const VectorSX ve = to_eigen(v);
  const VectorSX a0 = VectorSX::Zero(model.nv);
  DataSX data(model);
  // Position, rotation and the classical acceleration at zero joint acceleration (J̇ v).
  pinocchio::forwardKinematics(model, data, qe, ve, a0);
  pinocchio::updateFramePlacement(model, data, frame);
  const auto bias =
    pinocchio::getFrameClassicalAcceleration(model, data, frame, pinocchio::LOCAL_WORLD_ALIGNED);
  Eigen::Matrix<Scalar, 6, 1> bias6;
  bias6 << bias.linear(), bias.angular();
  Eigen::Matrix<Scalar, 6, Eigen::Dynamic> J(6, model.nv);
  J.setZero();
  pinocchio::computeFrameJacobian(model, data, qe, frame, pinocchio::LOCAL_WORLD_ALIGNED, J);
  const auto & placement = data.oMf[frame];
  return make_function(
    "frame_" + model.frames[frame].name, {q, v}, {"q", "v"}, p,
    {to_casadi(placement.translation()), to_casadi(placement.rotation()), to_casadi(J),
     to_casadi(bias6)},
    {"position", "rotation", "jacobian", "bias"});
}

casadi::Function com_kinematics(const ModelSX & model, const casadi::SX & p) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  casadi::SX v = casadi::SX::sym("v", model.nv);
  const VectorSX qe = to_eigen(q);
  const VectorSX a0 = VectorSX::Zero(model.nv);
  DataSX data(model);
  pinocchio::centerOfMass(model, data, qe, to_eigen(v), a0);
  const casadi::SX position = to_casadi(data.com[0]);
  const casadi::SX bias = to_casadi(data.acom[0]);
  DataSX data_j(model);
  pinocchio::jacobianCenterOfMass(model, data_j, qe);
  return make_function(
    "com", {q, v}, {"q", "v"}, p, {position, to_casadi(data_j.Jcom), bias},
    {"position", "jacobian", "bias"});
}

casadi::Function integrate(const ModelSX & model) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  casadi::SX dq = casadi::SX::sym("dq", model.nv);
  VectorSX out(model.nq);
  pinocchio::integrate(model, to_eigen(q), to_eigen(dq), out);
  return casadi::Function(
    "integrate", {q, dq}, {to_casadi(out)}, {"q", "dq"}, {"q_next"}, function_options());
}

casadi::Function difference(const ModelSX & model) {
  casadi::SX q0 = casadi::SX::sym("q0", model.nq);
  casadi::SX q1 = casadi::SX::sym("q1", model.nq);
  VectorSX out(model.nv);
  pinocchio::difference(model, to_eigen(q0), to_eigen(q1), out);
  return casadi::Function(
    "difference", {q0, q1}, {to_casadi(out)}, {"q0", "q1"}, {"dq"}, function_options());
}

}  // namespace dynmanip
