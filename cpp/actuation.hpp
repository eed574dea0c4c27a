// The actuation of uvms_pin/actuation/ in C++, for thrusters and fins: each thruster's chain from command to
// thrust (thruster.py, rotor.py, conversion.py), each fin's angle dynamics and lift and drag (fin.py), the
// three allocators (allocation.py; the bounded one on ProxQP's C++ API) and the path of pipeline.py's
// Actuation: fin_flow, command(tau, states, flow), then respond(states, commands, joint torques, fin commands,
// flow). Each follows its Python twin's operations in the same order (the formulas and their sources are in
// those modules' docstrings); uvms_pin/native_actuation.py builds them from the Python objects.
// A closed loop holds an Actuation and calls command and respond with its own Command and Response.
#pragma once

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "currents.hpp"
#include "plant.hpp"

namespace uvms_native {

// A bounded least-squares stage that ProxQP left unsolved: the stage, ProxQP's status and its iterations
// (the Python boundary raises uvms_pin's AllocationError with them): "status|stage|iterations".
struct AllocationFailed : std::runtime_error {
  AllocationFailed(const std::string &stage, const std::string &status, long iterations)
      : std::runtime_error(status + "|" + stage + "|" + std::to_string(iterations)),
        stage(stage), status(status), iterations(iterations) {}
  std::string stage, status;
  long iterations;
};

// rotor.py: the <dynamics> types. `parameters` in the Python constructor's order.
struct RotorModel {
  enum Kind { ZeroOrder, FirstOrder, Yoerger, Bessa } kind;
  std::vector<double> parameters;  // (), (tau), (alpha, beta), (Jmsp, Kv1, Kv2, Kt, Rm)
  int state_size() const { return kind == ZeroOrder ? 0 : 1; }
  double rate(double state, double input) const;
  double rotor_speed(double state, double input) const { return kind == ZeroOrder ? input : state; }
  double steady_state(double input) const;  // +-inf for an infinite input
  double steady_input(double rotor_speed) const;
};

// conversion.py: the <conversion> types. `parameters`: (k) for Basic, (kL, kR, dL, dR) for the dead zone;
// LinearInterp's table in `inputs`, `outputs` (checked by the Python constructor).
struct ThrustCurve {
  enum Kind { Basic, DeadZone, LinearInterp } kind;
  // `sign`: LinearInterp's -1 for a decreasing table, mirrored (T -> -T) for the inverse
  ThrustCurve(Kind kind, std::vector<double> parameters, std::vector<double> inputs, std::vector<double> outputs,
              double sign);
  double thrust(double rotor_speed) const;
  double rotor_speed_for(double thrust) const;

 private:
  std::vector<double> parameters_, inputs_, outputs_, mirrored_;  // mirrored_ = sign * outputs_
  double sign_;
};

// thruster.py's Thruster: the chain, stage by stage, for one thruster.
struct ThrusterChain {
  RotorModel rotor;
  ThrustCurve curve;
  double clamp_min, clamp_max, gain, thrust_min, thrust_max, thrust_efficiency, propeller_efficiency;
  double range_min, range_max;  // Thruster.thrust_range: the steady thrusts the chain can reach (N)
  double input(double command) const;               // gain * clamp(command)
  double thrust_of_speed(double rotor_speed) const;  // the efficiency, the curve and the thrust limits
  double thrust(double state, double command) const;
  double state_rate(double state, double command) const;
  double steady_state(double command) const;
  double steady_thrust(double command) const;
  double command_for(double thrust) const;  // the held command whose steady thrust is `thrust`
};

// fin.py's LiftDrag models on a velocity in the fin frame's x-y plane. `parameters` in the Python
// constructor's order: (K_L, K_D) for Quadratic; (area, rho, a0, alpha_stall, cla, cla_stall, cda, cda_stall)
// for TwoLines.
struct LiftDragModel {
  enum Kind { Quadratic, TwoLines } kind;
  std::vector<double> parameters;
  double angle_of_attack(const Vector3 &in_plane) const;  // folded into [-pi/2, pi/2] (rad)
  // LiftDrag.lift_range: (lowest, highest) angle of attack (rad) between which the lift rises with alpha
  std::pair<double, double> lift_range() const;
  // (L, D, dL/dalpha, dL/du, dD/dalpha, dD/du) at angle of attack alpha and speed u (LiftDrag.magnitudes)
  std::array<double, 6> magnitudes(double alpha, double speed) const;
  Vector3 force(const Vector3 &in_plane) const;           // L e_lift + D e_drag (N), fin frame
  Matrix3 force_jacobian(const Vector3 &in_plane) const;  // d force / d velocity (N s/m)
};

// fin.py's Fin: where it sits (body frame, FRD), its joint's limits, its angle's dynamics and its lift and drag.
struct FinModel {
  RotorModel dynamics;  // its state is the angle (rad)
  LiftDragModel lift_drag;
  Vector3 position;  // the fin's origin from the body origin (m)
  Matrix3 rotation;  // the fin frame at angle 0, to the body frame
  Vector3 axis;      // the unit joint axis, fin frame
  double lower, upper;  // the joint's <limit> (rad)
  double dynamics_input(double command) const;  // the command limited to [lower, upper]
  double command_for(double angle) const;       // the held command whose steady angle is `angle`
  Matrix3 frame_rotation(double angle) const;   // the fin frame at `angle`, to the body frame
  // the fin origin's velocity through the water (body frame) for the body twist nu and the current at the fin
  // (body frame, R^T v_c)
  Vector3 velocity_through_water(const Vector6 &nu, const Vector3 &current) const;
  double angle_of_attack(double angle, const Vector3 &velocity) const;  // the lift-drag model's, at `angle`
  // Fin.allocation_range: the (lower, upper) angles (rad) an allocation may ask for from `angle`, within the
  // limits: those whose angle of attack stays in lift_range(), widened to hold `angle`
  std::pair<double, double> allocation_range(double angle, const Vector3 &velocity) const;
  Vector6 wrench(double angle, const Vector3 &velocity) const;       // [F; r x F], body frame, body origin
  Vector6 wrench_rate(double angle, const Vector3 &velocity) const;  // d wrench / d angle at a fixed velocity
};

// Actuation.fin_flow's (nu, currents), as each fin's velocity through the water (body frame, m/s), one column
// per fin: what fin_wrenches and fin_effectiveness compute from them first.
struct FinFlow {
  Eigen::Matrix<double, 3, Eigen::Dynamic> velocity;
};

// The constants of pipeline.py and allocation.py the allocation over thrusters and fins uses (copied from
// the Python modules by uvms_pin/native_actuation.py).
struct FinAllocationConstants {
  double column_floor;    // pipeline.FIN_COLUMN_FLOOR (N/rad)
  double effective_rank;  // pipeline.EFFECTIVE_RANK
  double at_limit;        // allocation._AT_LIMIT
  double rank_tolerance;  // allocation._RANK_TOLERANCE
};

struct Command;

// allocation.py's Allocator: its matrix B (6, m), the limits (N) and the bounds within round-off of them
// (Allocator._at_lower, _at_upper) and the thrusters that take part (lower < upper).
struct AllocatorLimits {
  Matrix6x matrix;
  VectorX lower, upper, at_lower, at_upper;
  std::vector<bool> active;
};

// Allocator.allocate: thrusts for a body wrench, clipped to the limits, and what they realise.
class Allocator {
 public:
  explicit Allocator(AllocatorLimits limits);
  virtual ~Allocator() = default;
  int size() const { return static_cast<int>(limits_.lower.size()); }
  // Fills out.thrusts, realised_wrench, unrealised_wrench and saturated.
  void allocate(const Vector6 &wrench, Command &out);
  // Allocator.with_matrix: the same kind and options over another matrix (6, n) and limits (n,), set up in
  // place as the Python constructor sets up a new allocator (the limits' near-limit bounds, the active
  // columns, each kind's own arrays). The limits are the caller's to check (pipeline.py's fin limits hold 0).
  virtual void set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                          const FinAllocationConstants &constants);

 protected:
  // The thrusts before the final clip (each allocator's _thrusts).
  virtual void free_thrusts(const Vector6 &wrench, VectorX &out) = 0;
  AllocatorLimits limits_;
};

// PseudoInverseClipping (scaled = false) and DirectionPreservingScaling (scaled = true) on the Python
// allocator's pseudo-inverse (m, 6), zero rows for the inactive thrusters.
class PseudoInverseAllocator : public Allocator {
 public:
  PseudoInverseAllocator(AllocatorLimits limits, RowMatrixX pseudo_inverse, bool scaled);
  void set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                  const FinAllocationConstants &constants) override;

 protected:
  void free_thrusts(const Vector6 &wrench, VectorX &out) override;

 private:
  RowMatrixX pseudo_inverse_;
  bool scaled_;
};

// BoundedLeastSquares: the pseudo-inverse solution when it is within the limits, else the two ProxQP stages,
// set up as the Python allocator sets up its two dense QPs (same matrices, settings and order of calls).
struct BoundedLeastSquaresArrays {
  RowMatrixX minimum_norm;  // (m, 6) pinv(W B)
  Vector6 weights;          // W
  RowMatrixX weighted;      // (6, m) W B
  RowMatrixX hessian;       // (m, m) (W B)^T (W B): the nearest-wrench stage's H
  RowMatrixX range_basis;   // (rank, 6) the equality's rows on range(W B)
  RowMatrixX equality;      // (rank, m) range_basis (W B): the smallest-thrust stage's A
  double scale;             // the unit of the solved thrusts (N)
  bool unlimited;           // no finite limit: the pseudo-inverse is the answer
  double eps_abs, eps_rel;  // ProxQP's settings, as the Python problems have them
  long max_iter;
};

class BoundedLeastSquaresAllocator : public Allocator {
 public:
  BoundedLeastSquaresAllocator(AllocatorLimits limits, BoundedLeastSquaresArrays arrays);
  ~BoundedLeastSquaresAllocator() override;
  BoundedLeastSquaresAllocator(const BoundedLeastSquaresAllocator &) = delete;  // it owns its ProxQP problems
  BoundedLeastSquaresAllocator &operator=(const BoundedLeastSquaresAllocator &) = delete;
  // As a new BoundedLeastSquares with the same weights and ProxQP settings: its two problems are set up
  // again when a wrench first needs them (BoundedLeastSquares._problems), on the problems of that size
  // already allocated (one pair per rank of the equality), re-initialised as a new pair is.
  void set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                  const FinAllocationConstants &constants) override;

 protected:
  void free_thrusts(const Vector6 &wrench, VectorX &out) override;

 private:
  struct Problems;  // the two ProxQP problems (allocation.cpp), kept out of this header
  // A stage's solution; null for a smallest-thrusts stage ProxQP reports infeasible (allocation.py's _solved).
  const VectorX *solved(bool nearest);
  void set_up();  // init both problems of the arrays' size and rank, then their settings
  BoundedLeastSquaresArrays a_;
  std::vector<std::unique_ptr<Problems>> problems_;  // by rank of the equality (0..6); null until needed
  Problems *current_ = nullptr;  // the pair the arrays are set up on
  bool pending_ = false;         // set_matrix changed the arrays: the problems are set up on the next need
  double rank_tolerance_ = 0.0;  // set_matrix's, for the equality's rank
};

// ActuatorCommand of pipeline.py, with its Allocation's arrays.
struct Command {
  VectorX thrusts;            // (m + k,) allocated: the thrusts (N), then the fin angles (rad)
  VectorX commands;           // (m,) the held commands of those thrusts
  VectorX fin_commands;       // (k,) the held commands of those angles (rad)
  VectorX joint_torques;      // (n,) clipped to the effort limits
  VectorX tau;                // (nv,) [B f; joint torques]
  VectorX unrealised;         // (nv,) tau asked minus tau
  Vector6 realised_wrench;    // B f
  Vector6 unrealised_wrench;  // wrench asked minus B f
  std::vector<bool> saturated;  // (m + k,) a thrust or an angle at one of its limits
};

// Actuation.respond: what the rotors and fins deliver.
struct Response {
  VectorX thrusts;     // (m,) (N)
  VectorX fin_angles;  // (k,) (rad)
  Matrix6x fin_wrenches;  // (6, k) each fin's [F; r x F], body frame, about the body origin
  VectorX tau;         // (nv,) [B f + sum of the fin wrenches; joint torques]: the generalized force on the plant
  VectorX rate;        // (state_size,) the rotor and fin states' rates (rad/s^2, rad/s)
};

class Actuation {
 public:
  // `matrix` is the robot's thruster matrix (the applied force; the allocator has its own B). With fins the
  // allocator is set up at each command over B(q, zeta) (Allocator::set_matrix), as pipeline.py hands the
  // Python allocator's with_matrix each state's, with the fins' columns projected by `off_thrusters`
  // (Actuation._off_thrusters: I - P P^+ over the columns P of the thrusters that can push).
  Actuation(std::vector<ThrusterChain> thrusters, std::shared_ptr<Allocator> allocator, Matrix6x matrix,
            VectorX effort_limits, std::vector<FinModel> fins, FinAllocationConstants constants,
            Matrix6 off_thrusters);
  int state_size() const { return state_size_; }
  int rotor_size() const { return rotor_size_; }  // the rotor states; the fin angles follow them
  int n_thrusters() const { return static_cast<int>(thrusters_.size()); }
  int n_fins() const { return static_cast<int>(fins_.size()); }
  int nv() const { return 6 + static_cast<int>(effort_limits_.size()); }
  const std::vector<FinModel> &fins() const { return fins_; }

  // -- the fins' flow and effectiveness (fins.cpp) --
  // Actuation.fin_flow at time t, configuration q and velocity zeta, in `current` (null: still water).
  void fin_flow(double t, const In &q, const In &zeta, const Current *current, FinFlow &out);
  // Each fin's velocity through the water for the body twist nu and the current at each fin (3, k), body
  // frame (null: still water).
  void fin_velocities(const Vector6 &nu, const Eigen::Matrix<double, 3, Eigen::Dynamic> *currents,
                      FinFlow &out) const;
  // fin_effectiveness (6, k) at the angles, and fin_wrenches summed (6,)
  void fin_effectiveness(const VectorX &angles, const FinFlow &flow, Matrix6x &out) const;
  Vector6 fin_wrench(const VectorX &angles, const FinFlow &flow) const;
  // fin_allocation_ranges: each fin's allocation_range at its angle, into `lower` and `upper` (k,)
  void fin_allocation_ranges(const VectorX &angles, const FinFlow &flow, VectorX &lower, VectorX &upper) const;

  // Raises InputError for a tau of the wrong size or not finite (before anything is solved). `state` and
  // `flow` are read with fins only: the allocation is linearised about the fins' angles in `state`.
  void command(const In &tau, const In &state, const FinFlow &flow, Command &out);
  // thrusts, fin angles and wrenches, generalized force and state rates at actuator state `state` under held
  // commands, joint torques and fin commands, in `flow` (read with fins only).
  void respond(const In &state, const In &commands, const In &joint_torques, const In &fin_commands,
               const FinFlow &flow, Response &out) const;
  void respond(const In &state, const Command &command, const FinFlow &flow, Response &out) const {
    respond(state, command.commands, command.joint_torques, command.fin_commands, flow, out);
  }
  bool saturates(const In &commands) const;  // a held command's steady thrust at a limit of its range
  void steady_state(const In &commands, VectorX &out) const;

 private:
  void check(const In &values, long size, const char *field) const;
  // pipeline.py's Actuation._allocate_with_fins: out.thrusts (m + k), wrenches and saturated flags
  void allocate_with_fins(const Vector6 &wrench, const In &state, const FinFlow &flow, Command &out);
  std::vector<ThrusterChain> thrusters_;
  std::vector<int> offsets_;  // thruster i's rotor state index (-1: none), then fin i's angle state's
  std::shared_ptr<Allocator> allocator_;
  Matrix6x matrix_;
  VectorX effort_limits_;
  std::vector<FinModel> fins_;
  FinAllocationConstants constants_;
  Matrix6 off_thrusters_;
  int state_size_ = 0, rotor_size_ = 0;
  // allocate_with_fins' working memory
  VectorX angles_, per_unit_, ranges_lower_, ranges_upper_, lower_, upper_;
  Matrix6x fin_columns_, scaled_fins_, scaled_matrix_, allocated_, effective_;
  Command scaled_;
  // fin_flow's
  FlowRows fin_rows_;
  std::vector<Vector3> centres_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> fin_currents_;
};

}  // namespace uvms_native
