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
  e.M = RowMatrixX::Zero(nv_, nv_);
  e.n = e.g = e.tau = e.applied = VectorX::Zero(nv_);
  e.state_rate = VectorX::Zero(state_size);
  e.values = VectorX::Zero(conditions);
}

void CallbackLoop::evaluate(double t, const In &q, const double *state) {
  Evaluation &e = evaluation_;
  ++e.generation;
  e.t = t;
  e.q = q;
  e.zeta = Eigen::Map<const VectorX>(state, nv_);
  e.state = Eigen::Map<const VectorX>(state + nv_, state_size_);
  prepare(t, e.q, e.zeta, false);  // the law's force has g in it: n keeps it
  task_space(plant_.model(), plant_.data(), frame_, e.q, true, frame_jacobian_, e.task);
  e.M = plant_.mass();
  e.n = plant_.bias();
  e.g = gravity(e.q);
}

void CallbackLoop::rhs(double t, const double *y, double *dy) {
  ++n_rhs;
  configuration(y, q_);
  evaluation_.y = Eigen::Map<const VectorX>(y, size());
  try {
    evaluate(t, q_, y + nv_);
  } catch (const InputError &) {  // a trial stage's state that is no state: the step is rejected
    std::fill(dy, dy + size(), NaN);
    return;
  }
  law_(Phase::rhs);
  const Evaluation &e = evaluation_;
  Eigen::Map<VectorX>(dy + nv_, nv_) = plant_.accelerate(actuate(e.tau, y + rotors_));
  manifold_rates(e.q, e.zeta, dy);
  Eigen::Map<VectorX>(dy + 2 * nv_, state_size_) = e.state_rate;
}

void CallbackLoop::record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau,
                          double &V, double *monitors, double *actuators) {
  Evaluation &e = evaluation_;
  e.y.head(nv_).setZero();  // record.py: y = [0, the sample's state]
  e.y.tail(size() - nv_) = Eigen::Map<const VectorX>(state, size() - nv_);
  evaluate(t, q, state);
  law_(Phase::sample);
  e.applied = actuate(e.tau, state + rotors_ - nv_);
  law_(Phase::record);
  Eigen::Map<Vector6>{eta} = e.task.eta;
  Eigen::Map<Vector6>{p_e} = e.task.p_e;
  Eigen::Map<VectorX>(tau, nv_) = e.applied;
  V = NaN;
  record_actuators(e.tau, actuators);
  record_current(t, e.task.eta, monitors);
}

void CallbackLoop::conditions(double t, const double *y, double *values) {
  configuration(y, q_);
  evaluation_.y = Eigen::Map<const VectorX>(y, size());
  evaluate(t, q_, y + nv_);
  law_(Phase::conditions);
  Eigen::Map<VectorX>(values, condition_count()) = evaluation_.values;
}

}  // namespace uvms_native
