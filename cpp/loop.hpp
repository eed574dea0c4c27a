// The closed loop of uvms_pin/simulation/loop.py under the paper's region controller
// (uvms_pin/controller/region.py), in still water or a native current (currents.hpp), with the controller's
// force applied as it is or through a thrusters' actuation (actuation.hpp): its right-hand side in one call.
//
// The state is y = [delta (nv), zeta (nv), z (12, with integral action), rotor states (with an actuation)],
// integrated on the configuration manifold as loop.py does: q = integrate(q_ref, delta),
// delta_dot = dDifference(q_ref, q, ARG1) zeta.
// The law is eq. (23) with the regions' potentials (cpp/regions.cpp), the joint box of the joints' limits
// (uvms_pin/controller/joint_box.py) and the region integral z_dot = Gamma grad P, projected at |z_i| = z_max.
#pragma once

#include <vector>

#include "actuation.hpp"
#include "currents.hpp"
#include "dop853.hpp"
#include "plant.hpp"
#include "regions.hpp"

namespace uvms_native {

using Vector12 = Eigen::Matrix<double, 12, 1>;

// The joint box's bands (uvms_pin.controller.joint_box.JointBox): joint i of q index q_index[i], velocity
// index v_index[i], s_i = q_i - center_i; two-sided: f_i = s_i^2 - h_i^2; one-sided: e_i outside its bound.
struct JointBand {
  std::vector<Eigen::Index> q_index, v_index;
  std::vector<double> center, half_width, lower, upper;
  std::vector<char> two_sided;
  double gain = 0.0;
  std::int64_t shape = 0;  // PAPER (0) or DISTANCE (1)
};

// The fixed parameters of a RegionController.
struct RegionLaw {
  QuadraticStack vehicle, end_effector;
  VectorX damping;             // K_v (nv,)
  bool compensate = true;      // g_c = g(eta, q) (true) or 0
  bool attitude = false;       // some region reads an Euler angle: eta[3:], p_e[3:] and their rows computed
  bool integral = false;       // integral action: z (12,) in y
  Vector12 integral_gain = Vector12::Zero();
  double integral_limit = 0.0;
  bool joint_box = false;
  JointBand box;
};

// What a run (run.hpp) integrates and records: the plant on the configuration manifold (y = [delta (nv),
// zeta (nv), the law's state (control_size), rotor states (with an actuation)]), in still water or a native
// current, under a law's force applied as it is or through a thrusters' actuation. A subclass is the law:
// the region law (ClosedLoop, below) or a controller outside the native core (callback_loop.hpp).
class Loop : public System {
 public:
  // `current`: the water's motion, null for still water. `actuation`: the thrusters between the law and the
  // plant (the law's force allocated, commanded, and delivered by the rotors, whose states join y), null for
  // none. The loop keeps the plant, the current and the actuation by reference: they outlive it.
  Loop(Plant &plant, int end_effector_frame, const In &q_ref, Eigen::Index control_size, const Current *current,
       Actuation *actuation);

  Eigen::Index size() const override { return rotors_ + rotor_size(); }
  // the offset of the rotor states in y, and their count
  Eigen::Index rotors() const { return rotors_; }
  Eigen::Index rotor_size() const { return actuation_ == nullptr ? 0 : actuation_->state_size(); }
  const Actuation *actuation() const { return actuation_; }
  Eigen::Index nv() const { return nv_; }
  Plant &plant() { return plant_; }
  Eigen::Index nq() const { return q_.size(); }
  long n_rhs = 0;

  // q = integrate(q_ref, delta) (nq,).
  void configuration(const double *delta, VectorX &q) const;
  // Move q_ref to the configuration of y, and delta in y to zero (loop.py's ClosedLoop.rebase).
  void rebase(double *y);
  const VectorX &q_ref() const { return q_ref_; }
  void set_q_ref(const In &q_ref) { q_ref_ = q_ref; }  // the Python loop's, when scipy integrates (native_loop.py)

  // eta and p_e at q with all their angles, from a kinematic pass of its own (no Jacobian).
  void poses(const In &q, Vector6 &eta, Vector6 &p_e);
  // g(eta, q) (nv,): gravity and buoyancy, from the loop's own working memory (the dry share kept apart).
  const VectorX &gravity(const In &q);

  // What a run keeps at one sample (uvms_pin/simulation/record.py) at time t and configuration q, from y
  // without delta (`state`: zeta, the law's state, the rotor states): eta, p_e (6,), tau (nv,: the force
  // that reached the plant), V, the law's monitors in monitor_count() entries, and with an actuation
  // actuator_count() entries: the force requested (nv), the commands (m), the thrusts delivered (m), 1 if
  // the allocation saturated, else 0, and with k fins their commands (k), angles (k) and forces (3 k, fin by
  // fin: the body-frame F of each).
  virtual void record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau,
                      double &V, double *monitors, double *actuators) = 0;
  virtual Eigen::Index monitor_count() const = 0;
  Eigen::Index actuator_count() const;
  // The entry conditions the law evaluates itself (a Python controller's entry_conditions()), after the
  // run's own regions (RunSpec): their values at (t, y) into `values` (condition_count()), <= 0 once entered.
  virtual Eigen::Index condition_count() const { return 0; }
  virtual void conditions(double /*t*/, const double * /*y*/, double * /*values*/) {}

 protected:
  // the plant's evaluation at (q, zeta), in the loop's current at t if it has one; `weightless`: n without g
  void prepare(double t, const In &q, const In &zeta, bool weightless, Terms terms = Terms::mass_and_forces);
  // the force that reaches the plant for the law's `tau` at (t, q, zeta) (`tau` itself without an actuation),
  // and with one the rotor and fin states' rates in response_.rate
  const VectorX &actuate(const VectorX &tau, double t, const In &q, const In &zeta, const double *rotors);
  // dy/dt of delta and of the rotors (with an actuation) at q: dDifference(q_ref, q, ARG1) zeta
  void manifold_rates(const In &q, const In &zeta, double *dy);
  // record.py's actuator series for the law's `requested` force, after actuate()
  void record_actuators(const VectorX &requested, double *actuators) const;
  // record.py's CURRENT_MONITORS: the current's velocity at the vehicle's origin eta[:3] (3,), in a current
  void record_current(double t, const Vector6 &eta, double *monitors);
  // Terms.mass_rate_power, 1/2 zeta^T (dM/dt) zeta (W), after prepare() and gravity() at the same state
  // (`weightless`: prepare's), from the plant's RNEA and each joint block's twist and bias acceleration
  double mass_rate_power(const In &zeta, bool weightless) const;

  Plant &plant_;
  const Current *current_;
  Actuation *actuation_;
  pinocchio::FrameIndex frame_;
  Eigen::Index nv_, rotors_;
  Command command_;
  Response response_;
  FinFlow flow_;  // each fin's velocity through the water, with fins
  FlowRows vehicle_flow_;  // the current at the vehicle, for the record
  VectorX q_ref_, q_, zeta_, gravity_, dry_gravity_;
  Eigen::MatrixXd d_difference_;
  TaskSpace full_task_;
  Matrix6x frame_jacobian_;  // task_space's working memory
  pinocchio::Data own_, own_fluid_;  // gravity and the poses, apart from the plant's working memory
};

// The region law: the loop under the paper's RegionController.
class ClosedLoop : public Loop {
 public:
  // `compensator`: the plant whose g(eta, q) the law compensates, if not this one (a robustness study's
  // nominal model; RegionController's gravity_compensation=<Robot>); null for this plant's. The loop keeps
  // it by reference: it outlives the loop.
  ClosedLoop(Plant &plant, RegionLaw law, int end_effector_frame, const In &q_ref, Plant *compensator = nullptr,
             const Current *current = nullptr, Actuation *actuation = nullptr);

  const RegionLaw &law() const { return law_; }

  // dy/dt at (t, y) (loop.py's ClosedLoop.rhs). A y whose configuration is no state (not finite, too far, a
  // quaternion off unit norm) gets a NaN rate, so that the integrator rejects the step; a singular M, a rate
  // or a force that is not finite raises InputError, an allocation ProxQP left unsolved AllocationFailed.
  void rhs(double t, const double *y, double *dy) override;

  // tau of eq. (23) with the joint box, and the potentials' gradient [dP_V/d eta; dP_M/d p_e] (12,), at an
  // evaluation of the plant (prepare) whose task space is `task`; z the integral (null without). With the
  // plant's own exact compensation (cancels()), tau leaves g_c = g out, as the plant's n then does.
  void torque(const In &q, const In &zeta, const double *z, const TaskSpace &task, VectorX &tau, Vector12 &gradient);
  // The law compensates the plant's own g exactly and its force reaches the plant as it is: the loop then
  // leaves g out of both tau and n, so that it cancels exactly, as it does on the Python path (whose g and n
  // share Pinocchio's gravity passes). Through an actuation the force is allocated with its g, so g stays.
  bool cancels() const { return law_.compensate && compensator_ == nullptr && actuation_ == nullptr; }
  // The joint box's P_J (J), and dP_J/dq_i added to `force` (nv,) on the joint rows; per band, P_i in `parts`.
  double joint_potential(const In &q, VectorX &force, std::vector<double> *parts) const;

  // The sample (cpp/record.cpp; record.py with RegionController.record): the monitors are dV/dt predicted,
  // |grad P|, |J^T grad P|, P:joint limits (with the box), each objective's f and P (the vehicle's, then the
  // end effector's), z (12, with integral action), the current at the vehicle (3, NED, in a current).
  void record(double t, const In &q, const double *state, double *eta, double *p_e, double *tau, double &V,
              double *monitors, double *actuators) override;
  Eigen::Index monitor_count() const override;

 private:
  Plant *compensator_;
  RegionLaw law_;
  VectorX tau_, compensation_, box_force_, pull_;
  Vector12 gradient_;
  std::vector<double> values_, potentials_;  // the record's f_j and P_j, the vehicle's then the end effector's
  TaskSpace task_;
};

}  // namespace uvms_native
