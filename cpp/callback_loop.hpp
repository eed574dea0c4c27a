// The closed loop of uvms_pin/simulation/loop.py under a controller outside the native core: a Python one,
// whose law bind_loop.cpp makes from a callable (uvms_pin/simulation/native_terms.py reads and writes its
// Evaluation). The plant, the manifold, the actuation, the events and the samples are C++; the force (and
// the controller's state rate) come from one call of the law per right-hand side, which reads the
// evaluation the loop wrote before it: the state, the task space of eq. (4), M, n and g.
#pragma once

#include <functional>

#include "loop.hpp"

namespace uvms_native {

// What the law reads and writes at one evaluation. The loop writes the state and the plant's terms before
// each call, and only once the state is checked (a state that is no state leaves them as they were); the law
// writes tau (and state_rate at a right-hand side, values for the entry conditions). The arrays keep their
// sizes from construction on (the Python side holds views of them).
struct Evaluation {
  double t = 0.0;                 // s
  VectorX y, q, zeta, state;      // the integrator's y, its configuration, velocity and the controller's state
  TaskSpace task;                 // eta, p_e and J of eq. (4), every angle computed
  // the same two packed for one copy each on the Python side: [q, zeta] (nq + nv), and [J (row-major), eta,
  // p_e] (12 nv + 12), uvms_pin/terms.py's task-space buffer
  VectorX q_zeta, task_values;
  RowMatrixX M;                   // M(q) (nv, nv)
  VectorX n, g;                   // n = C zeta + D zeta + g and g (nv,), eq. (6)
  VectorX mass_rate;              // (1,) 1/2 zeta^T (dM/dt) zeta (W): Terms.mass_rate_power
  VectorX tau, state_rate;        // written by the law: the force (nv,) and the state's rate (k,)
  VectorX applied;                // at a sample: the force that reached the plant (nv,), for the law's record
  VectorX values;                 // written by the law: the entry conditions' values
};

// What the loop asks of the law: the force and the state's rate (a right-hand side), the force (a sample),
// the record of a sample once the applied force is known, the entry conditions' values.
enum class Phase : int { rhs = 0, sample = 1, record = 2, conditions = 3 };

class CallbackLoop : public Loop {
 public:
  using Law = std::function<void(Phase, double)>;  // the phase, and the evaluation's time t (s)

  // `state_size`: the controller's own state k (it follows zeta in y); `conditions`: how many entry
  // conditions the law evaluates. See Loop for the rest.
  CallbackLoop(Plant &plant, int end_effector_frame, const In &q_ref, Eigen::Index state_size,
               Eigen::Index conditions, Law law, const Current *current = nullptr, Actuation *actuation = nullptr);

  // dy/dt at (t, y): evaluate, the law's force, actuate, accelerate (loop.py's ClosedLoop.rhs). A y whose
  // configuration is no state gets a NaN rate, as ClosedLoop::rhs; what the law raises goes through.
  void rhs(double t, const double *y, double *dy) override;
  // The sample (Loop::record; record.py's Recorder): V is NaN and the monitors are the current at the
  // vehicle only (in a current): the law's record phase keeps the controller's record() itself.
  void record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau, double &V,
              double *monitors, double *actuators) override;
  Eigen::Index monitor_count() const override { return current_ != nullptr ? 3 : 0; }
  Eigen::Index condition_count() const override { return evaluation_.values.size(); }
  // The law's entry conditions at (t, y) (integrate.py's Events: condition(loop.evaluate(t, y))).
  void conditions(double t, const double *y, double *values) override;

  Evaluation &evaluation() { return evaluation_; }

 private:
  // The evaluation at time t, configuration q and `state` (zeta, then the controller's state) of y: the
  // plant's prepare (InputError for a state that is no state, before anything is written), the task space,
  // M, n, g and the mass-rate power.
  void evaluate(double t, const In &q, const double *state, const Eigen::Ref<const VectorX> &y);

  Law law_;
  Eigen::Index state_size_;
  Evaluation evaluation_;
};

}  // namespace uvms_native
