// One concern: what a run keeps at each sample (loop.hpp's Loop::record), as
// uvms_pin/simulation/record.py's Recorder and RegionController.record compute it.
#include <algorithm>
#include <cmath>

#include "loop.hpp"

namespace uvms_native {

namespace {

// Add g = -J^T W of `model`'s inertias (Pinocchio's generalized gravity) at the placements and WORLD Jacobians
// of a plant evaluation in `data` (the model's tree, which the displaced fluid's model shares): W the earth-frame
// weight of each body, on the columns of the joints that carry it (Featherstone 2008, sec. 5.3), with no
// pass of its own.
void add_gravity(const pinocchio::Model &model, const pinocchio::Data &data, VectorX &g) {
  for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints); ++i) {
    const Vector6 weight = data.oMi[i].act(model.inertias[i] * data.oMi[i].actInv(model.gravity)).toVector();
    for (pinocchio::JointIndex j : model.supports[i])
      for (int c = 0; j > 0 && c < model.nvs[j]; ++c) {
        const Eigen::Index column = model.idx_vs[j] + c;
        g[column] -= data.J.col(column).dot(weight);
      }
  }
}

}  // namespace

Eigen::Index ClosedLoop::monitor_count() const {
  const auto objectives = static_cast<Eigen::Index>(law_.vehicle.d.size() + law_.end_effector.d.size());
  return 3 + (law_.joint_box ? 1 : 0) + 2 * objectives + (law_.integral ? 12 : 0) + (current_ != nullptr ? 3 : 0);
}

Eigen::Index Loop::actuator_count() const {
  return actuation_ == nullptr ? 0 : nv_ + 2 * actuation_->n_thrusters() + 1 + 5 * actuation_->n_fins();
}

void ClosedLoop::record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau,
                        double &V, double *monitors, double *actuators) {
  // the state without delta: zeta, then z (with integral action), then the rotors (with an actuation)
  const Eigen::Map<const VectorX> zeta(state, nv_);
  const double *z = law_.integral ? state + nv_ : nullptr;
  // no acceleration to solve for: no M (the kinetic energy from the twists)
  prepare(t, q, zeta, cancels(), Terms::forces);
  pinocchio::Data &data = plant_.data();
  // the record's task space has every angle (Terms.eta, Terms.J); the law's, only if a region reads one
  // (task_space without the attitude is this one with the angles and their rows zero)
  task_space(plant_.model(), data, frame_, q, true, frame_jacobian_, full_task_);
  task_ = full_task_;
  if (!law_.attitude) {
    task_.eta.tail<3>().setZero();
    task_.p_e.tail<3>().setZero();
    task_.J.middleRows<3>(3).setZero();
    task_.J.bottomRows<3>().setZero();
  }
  // the force the plant received (ClosedLoop.applied): the law's, or what the thrusters delivered of it
  torque(q, zeta, z, task_, tau_, gradient_);
  const VectorX &applied = actuate(tau_, t, q, zeta, state + rotors_ - nv_);
  Eigen::Map<VectorX> force(tau, nv_);
  force = applied;
  if (cancels()) {  // g then only joins the force the plant received: from this evaluation, dry plus buoyancy
    gravity_.setZero(nv_);
    add_gravity(plant_.model(), data, gravity_);
    add_gravity(plant_.fluid_model(), data, gravity_);
    force += gravity_;
  } else {
    gravity(q);  // its dry share for the mass-rate power, from Pinocchio's passes, as the law's compensation
  }
  record_actuators(tau_, actuators);
  Eigen::Map<Vector6>{eta} = full_task_.eta;
  Eigen::Map<Vector6>{p_e} = full_task_.p_e;
  const QuadraticStack &vehicle = law_.vehicle, &end_effector = law_.end_effector;
  const std::size_t m_V = vehicle.d.size();
  std::vector<double> &f = values_, &P = potentials_;
  Vector6 gradient_V = Vector6::Zero(), gradient_M = Vector6::Zero();
  const double P_V = quadratic_potentials(full_task_.eta, vehicle, gradient_V, f.data(), P.data());
  const double P_M = quadratic_potentials(full_task_.p_e, end_effector, gradient_M, f.data() + m_V, P.data() + m_V);
  Vector12 gradient;
  gradient << gradient_V, gradient_M;
  box_force_.setZero();
  const double P_J = law_.joint_box ? joint_potential(q, box_force_, nullptr) : 0.0;
  // Terms.kinetic_energy (from the twists) and Terms.mass_rate_power
  const double kinetic = plant_.kinetic_energy();
  const double mass_rate = mass_rate_power(zeta, cancels());
  V = kinetic + P_V + P_M + P_J;
  const Vector12 task_rate = full_task_.J * zeta;
  Eigen::Index i = 0;
  monitors[i++] = zeta.dot(applied - plant_.bias()) + mass_rate + gradient.dot(task_rate) + box_force_.dot(zeta);
  monitors[i++] = std::hypot(gradient.norm(), box_force_.norm());
  pull_.noalias() = full_task_.J.transpose() * gradient;
  monitors[i++] = (pull_ + box_force_).norm();
  if (law_.joint_box) monitors[i++] = P_J;
  for (std::size_t j = 0; j < f.size(); ++j) {
    monitors[i++] = f[j];
    monitors[i++] = P[j];
  }
  if (z != nullptr)
    for (int k = 0; k < 12; ++k) monitors[i++] = z[k];
  record_current(t, full_task_.eta, monitors + i);
}

double Loop::mass_rate_power(const In &zeta, bool weightless) const {
  // zeta . C_RB zeta (RNEA at zero acceleration, in data.tau, less the dry gravity: without g when prepare
  // left it out) plus sum_k V_k^T M_A,k Jdot_k zeta
  const pinocchio::Data &data = plant_.data();
  double power = weightless ? zeta.dot(data.tau) : zeta.dot(data.tau - dry_gravity_);
  const Blocks &blocks = plant_.blocks();
  for (std::size_t k = 0; k < blocks.twists.size(); ++k)
    power += blocks.twists[k].dot(plant_.fluid().block_added_mass[k] * blocks.biases[k]);
  return power;
}

void Loop::record_actuators(const VectorX &requested, double *actuators) const {
  if (actuation_ == nullptr) return;
  // record.py's actuator series: requested, commands, thrusts, saturated, the fins'
  const Eigen::Index m = actuation_->n_thrusters();
  Eigen::Map<VectorX>(actuators, nv_) = requested;
  Eigen::Map<VectorX>(actuators + nv_, m) = command_.commands;
  Eigen::Map<VectorX>(actuators + nv_ + m, m) = response_.thrusts;
  const auto &saturated = command_.saturated;
  actuators[nv_ + 2 * m] = std::find(saturated.begin(), saturated.end(), true) != saturated.end() ? 1.0 : 0.0;
  // the fins' series: commands, angles, forces (record.py's "fin commands", "fin angles", "fin forces")
  const Eigen::Index k = actuation_->n_fins();
  double *fins = actuators + nv_ + 2 * m + 1;
  Eigen::Map<VectorX>(fins, k) = command_.fin_commands;
  Eigen::Map<VectorX>(fins + k, k) = response_.fin_angles;
  Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic>>(fins + 2 * k, 3, k) = response_.fin_wrenches.topRows<3>();
}

void Loop::record_current(double t, const Vector6 &eta, double *monitors) {
  if (current_ == nullptr) return;
  // record.py: the current's velocity at the vehicle's origin, eta[:3] (CURRENT_MONITORS)
  current_->rows(t, {eta.head<3>()}, vehicle_flow_);
  for (int k = 0; k < 3; ++k) monitors[k] = vehicle_flow_.velocity(0, k);
}

}  // namespace uvms_native
