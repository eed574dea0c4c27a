// One concern: the closed loop under a law outside the native core (callback_loop.hpp), in the order of
// uvms_pin/simulation/loop.py's ClosedLoop.rhs (evaluate, torque, actuate, accelerate, the manifold) and
// record.py's Recorder (evaluate, the applied force, the controller's record).
#include "callback_loop.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace uvms_native {

namespace {
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

CallbackLoop::CallbackLoop(Plant &plant, int end_effector_frame, const In &q_ref, Eigen::Index state_size,
                           Eigen::Index conditions, Law law, const Current *current, Actuation *actuation)
    : Loop(plant, end_effector_frame, q_ref, state_size, current, actuation),
      law_(std::move(law)),
      state_size_(state_size) {
  if (state_size < 0 || conditions < 0) throw InputError("state_size", "must not be negative");
  Evaluation &e = evaluation_;
  e.y = VectorX::Zero(size());
  e.q = VectorX::Zero(nq());
  e.zeta = VectorX::Zero(nv_);
  e.state = VectorX::Zero(state_size);
  e.task.eta.setZero();
  e.task.p_e.setZero();
  e.task.J = RowMatrixX::Zero(12, nv_);
  e.q_zeta = VectorX::Zero(nq() + nv_);
  e.task_values = VectorX::Zero(12 * nv_ + 12);
  e.M = RowMatrixX::Zero(nv_, nv_);
  e.n = e.g = e.tau = e.applied = VectorX::Zero(nv_);
  e.mass_rate = VectorX::Zero(1);
  e.state_rate = VectorX::Zero(state_size);
  e.values = VectorX::Zero(conditions);
}

void CallbackLoop::evaluate(double t, const In &q, const double *state, const Eigen::Ref<const VectorX> &y) {
  const Eigen::Map<const VectorX> zeta(state, nv_);
  prepare(t, q, zeta, false);  // the law's force has g in it: n keeps it
  Evaluation &e = evaluation_;
  e.t = t;
  e.y = y;
  e.q = q;
  e.zeta = zeta;
  e.state = Eigen::Map<const VectorX>(state + nv_, state_size_);
  task_space(plant_.model(), plant_.data(), frame_, e.q, true, frame_jacobian_, e.task);
  e.q_zeta << e.q, e.zeta;
  e.task_values << Eigen::Map<const VectorX>(e.task.J.data(), 12 * nv_), e.task.eta, e.task.p_e;
  e.M = plant_.mass();
  e.n = plant_.bias();
  e.g = gravity(e.q);
  e.mass_rate[0] = mass_rate_power(e.zeta, false);
}

void CallbackLoop::rhs(double t, const double *y, double *dy) {
  ++n_rhs;
  configuration(y, q_);
  try {
    evaluate(t, q_, y + nv_, Eigen::Map<const VectorX>(y, size()));
  } catch (const InputError &) {  // a trial stage's state that is no state: the step is rejected
    std::fill(dy, dy + size(), NaN);
    return;
  }
  law_(Phase::rhs, t);
  const Evaluation &e = evaluation_;
  Eigen::Map<VectorX>(dy + nv_, nv_) = plant_.accelerate(actuate(e.tau, t, e.q, e.zeta, y + rotors_));
  manifold_rates(e.q, e.zeta, dy);
  Eigen::Map<VectorX>(dy + 2 * nv_, state_size_) = e.state_rate;
}

void CallbackLoop::record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau,
                          double &V, double *monitors, double *actuators) {
  Evaluation &e = evaluation_;
  VectorX y(size());  // record.py: y = [0, the sample's state]
  y << VectorX::Zero(nv_), Eigen::Map<const VectorX>(state, size() - nv_);
  evaluate(t, q, state, y);
  law_(Phase::sample, t);
  e.applied = actuate(e.tau, t, e.q, e.zeta, state + rotors_ - nv_);
  law_(Phase::record, t);
  Eigen::Map<Vector6>{eta} = e.task.eta;
  Eigen::Map<Vector6>{p_e} = e.task.p_e;
  Eigen::Map<VectorX>(tau, nv_) = e.applied;
  V = NaN;
  record_actuators(e.tau, actuators);
  record_current(t, e.task.eta, monitors);
}

void CallbackLoop::conditions(double t, const double *y, double *values) {
  configuration(y, q_);
  evaluate(t, q_, y + nv_, Eigen::Map<const VectorX>(y, size()));
  law_(Phase::conditions, t);
  Eigen::Map<VectorX>(values, condition_count()) = evaluation_.values;
}

}  // namespace uvms_native
