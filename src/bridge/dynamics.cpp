#include "bridge.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace dynmanip {

casadi::Function mass_matrix(const ModelSX & model, const casadi::SX & p) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  DataSX data(model);
  pinocchio::crba(model, data, to_eigen(q));
  data.M.triangularView<Eigen::StrictlyLower>() =
    data.M.transpose().triangularView<Eigen::StrictlyLower>();
  return make_function("M", {q}, {"q"}, p, {to_casadi(data.M)}, {"M"});
}

casadi::Function inverse_mass_matrix(const ModelSX & model, const casadi::SX & p) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  DataSX data(model);
  pinocchio::computeMinverse(model, data, to_eigen(q));
  data.Minv.triangularView<Eigen::StrictlyLower>() =
    data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
  return make_function("Minv", {q}, {"q"}, p, {to_casadi(data.Minv)}, {"Minv"});
}

casadi::Function nonlinear_effects(const ModelSX & model, const casadi::SX & p) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  casadi::SX v = casadi::SX::sym("v", model.nv);
  DataSX data(model);
  pinocchio::nonLinearEffects(model, data, to_eigen(q), to_eigen(v));
  return make_function("h", {q, v}, {"q", "v"}, p, {to_casadi(data.nle)}, {"h"});
}

}  // namespace dynmanip
