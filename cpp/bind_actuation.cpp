// One concern: the Python bindings of the native actuation (actuation.hpp). uvms_pin/native_actuation.py
// builds its objects from the Python ones and raises uvms_pin's errors for what they refuse.
#include <memory>
#include <optional>
#include <utility>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "actuation.hpp"

namespace nb = nanobind;

namespace uvms_native {

namespace {

// The Python flow (nu, currents (k, 3) or None) as each fin's velocity through the water.
FinFlow flow_of(const Actuation &actuation, const Vector6 &nu, const std::optional<RowMatrixX> &currents) {
  FinFlow flow;
  if (!currents) {
    actuation.fin_velocities(nu, nullptr, flow);
    return flow;
  }
  if (currents->rows() != actuation.n_fins() || currents->cols() != 3 || !currents->allFinite())
    throw InputError("flow", "needs a finite current (3,) at each fin");
  const Eigen::Matrix<double, 3, Eigen::Dynamic> columns = currents->transpose();
  actuation.fin_velocities(nu, &columns, flow);
  return flow;
}

}  // namespace

void bind_actuation(nb::module_ &m) {
  nb::exception<AllocationFailed>(m, "AllocationFailed", PyExc_RuntimeError);

  nb::class_<RotorModel>(m, "RotorModel", "A rotor model of uvms_pin/actuation/rotor.py, native.")
      .def("__init__",
           [](RotorModel *self, int kind, std::vector<double> parameters) {
             static const std::size_t counts[] = {0, 1, 2, 5};  // ZeroOrder, FirstOrder, Yoerger, Bessa
             if (kind < RotorModel::ZeroOrder || kind > RotorModel::Bessa) throw InputError("kind", "unknown");
             if (parameters.size() != counts[kind]) throw InputError("parameters", "has the wrong count for kind");
             new (self) RotorModel{static_cast<RotorModel::Kind>(kind), std::move(parameters)};
           },
           nb::arg("kind"), nb::arg("parameters"), "kind: 0 ZeroOrder, 1 FirstOrder, 2 Yoerger, 3 Bessa.")
      .def_prop_ro("state_size", &RotorModel::state_size)
      .def("rate", &RotorModel::rate, nb::arg("state"), nb::arg("input"))
      .def("rotor_speed", &RotorModel::rotor_speed, nb::arg("state"), nb::arg("input"))
      .def("steady_state", &RotorModel::steady_state, nb::arg("input"))
      .def("steady_input", &RotorModel::steady_input, nb::arg("rotor_speed"));

  nb::class_<ThrustCurve>(m, "ThrustCurve", "A thrust curve of uvms_pin/actuation/conversion.py, native.")
      .def("__init__",
           [](ThrustCurve *self, int kind, std::vector<double> parameters, std::vector<double> inputs,
              std::vector<double> outputs, double sign) {
             static const std::size_t counts[] = {1, 4, 0};  // Basic, dead zone, LinearInterp
             if (kind < ThrustCurve::Basic || kind > ThrustCurve::LinearInterp) throw InputError("kind", "unknown");
             if (parameters.size() != counts[kind]) throw InputError("parameters", "has the wrong count for kind");
             if (kind == ThrustCurve::LinearInterp && (inputs.size() < 2 || inputs.size() != outputs.size()))
               throw InputError("inputs", "needs two or more knots, one output each");
             new (self) ThrustCurve(static_cast<ThrustCurve::Kind>(kind), std::move(parameters), std::move(inputs),
                                    std::move(outputs), sign);
           },
           nb::arg("kind"), nb::arg("parameters"), nb::arg("inputs"), nb::arg("outputs"), nb::arg("sign"),
           "kind: 0 Basic, 1 Bessa's dead zone, 2 LinearInterp.")
      .def("thrust", &ThrustCurve::thrust, nb::arg("rotor_speed"))
      .def("rotor_speed_for", &ThrustCurve::rotor_speed_for, nb::arg("thrust"));

  nb::class_<ThrusterChain>(m, "ThrusterChain", "A Thruster's chain from command to thrust, native.")
      .def("__init__",
           [](ThrusterChain *self, const RotorModel &rotor, const ThrustCurve &curve, std::pair<double, double> clamp,
              double gain, std::pair<double, double> limits, double thrust_efficiency, double propeller_efficiency,
              std::pair<double, double> range) {
             new (self) ThrusterChain{rotor,        curve,        clamp.first,          clamp.second,
                                      gain,         limits.first, limits.second,        thrust_efficiency,
                                      propeller_efficiency,       range.first,          range.second};
           },
           nb::arg("rotor"), nb::arg("curve"), nb::arg("command_clamp"), nb::arg("gain"), nb::arg("thrust_limits"),
           nb::arg("thrust_efficiency"), nb::arg("propeller_efficiency"), nb::arg("thrust_range"))
      .def("thrust", &ThrusterChain::thrust, nb::arg("state"), nb::arg("command"))
      .def("state_rate", &ThrusterChain::state_rate, nb::arg("state"), nb::arg("command"))
      .def("steady_state", &ThrusterChain::steady_state, nb::arg("command"))
      .def("steady_thrust", &ThrusterChain::steady_thrust, nb::arg("command"))
      .def("command_for", &ThrusterChain::command_for, nb::arg("thrust"));

  nb::class_<LiftDragModel>(m, "LiftDragModel", "A lift-drag model of uvms_pin/actuation/fin.py, native.")
      .def("__init__",
           [](LiftDragModel *self, int kind, std::vector<double> parameters) {
             static const std::size_t counts[] = {2, 8};  // Quadratic, TwoLines
             if (kind < LiftDragModel::Quadratic || kind > LiftDragModel::TwoLines) throw InputError("kind", "unknown");
             if (parameters.size() != counts[kind]) throw InputError("parameters", "has the wrong count for kind");
             new (self) LiftDragModel{static_cast<LiftDragModel::Kind>(kind), std::move(parameters)};
           },
           nb::arg("kind"), nb::arg("parameters"), "kind: 0 Quadratic, 1 TwoLines.")
      .def("angle_of_attack", &LiftDragModel::angle_of_attack, nb::arg("velocity"))
      .def("lift_range", &LiftDragModel::lift_range)
      .def("magnitudes", &LiftDragModel::magnitudes, nb::arg("alpha"), nb::arg("speed"))
      .def("force", &LiftDragModel::force, nb::arg("velocity"))
      .def("force_jacobian", &LiftDragModel::force_jacobian, nb::arg("velocity"));

  nb::class_<FinModel>(m, "FinModel", "A Fin of uvms_pin/actuation/fin.py, native.")
      .def("__init__",
           [](FinModel *self, const RotorModel &dynamics, const LiftDragModel &lift_drag, const Vector3 &position,
              const Matrix3 &rotation, const Vector3 &axis, std::pair<double, double> limits) {
             new (self) FinModel{dynamics, lift_drag, position, rotation, axis, limits.first, limits.second};
           },
           nb::arg("dynamics"), nb::arg("lift_drag"), nb::arg("position"), nb::arg("rotation"), nb::arg("axis"),
           nb::arg("angle_limits"))
      .def("dynamics_input", &FinModel::dynamics_input, nb::arg("command"))
      .def("command_for", &FinModel::command_for, nb::arg("angle"))
      .def("frame_rotation", &FinModel::frame_rotation, nb::arg("angle"))
      .def("velocity_through_water", &FinModel::velocity_through_water, nb::arg("nu"), nb::arg("current"))
      .def("angle_of_attack", &FinModel::angle_of_attack, nb::arg("angle"), nb::arg("velocity"))
      .def("allocation_range", &FinModel::allocation_range, nb::arg("angle"), nb::arg("velocity"))
      .def("wrench", &FinModel::wrench, nb::arg("angle"), nb::arg("velocity"))
      .def("wrench_rate", &FinModel::wrench_rate, nb::arg("angle"), nb::arg("velocity"));

  nb::class_<FinAllocationConstants>(m, "FinAllocationConstants", "pipeline.py's and allocation.py's constants.")
      .def("__init__",
           [](FinAllocationConstants *self, double column_floor, double effective_rank, double at_limit,
              double rank_tolerance) {
             new (self) FinAllocationConstants{column_floor, effective_rank, at_limit, rank_tolerance};
           },
           nb::arg("column_floor"), nb::arg("effective_rank"), nb::arg("at_limit"), nb::arg("rank_tolerance"));

  nb::class_<Command>(m, "Command", "ActuatorCommand's arrays (filled by Actuation.command).")
      .def(nb::init<>())
      .def_prop_ro("thrusts", [](const Command &c) { return VectorX(c.thrusts); })
      .def_prop_ro("commands", [](const Command &c) { return VectorX(c.commands); })
      .def_prop_ro("fin_commands", [](const Command &c) { return VectorX(c.fin_commands); })
      .def_prop_ro("joint_torques", [](const Command &c) { return VectorX(c.joint_torques); })
      .def_prop_ro("tau", [](const Command &c) { return VectorX(c.tau); })
      .def_prop_ro("unrealised", [](const Command &c) { return VectorX(c.unrealised); })
      .def_prop_ro("realised_wrench", [](const Command &c) { return Vector6(c.realised_wrench); })
      .def_prop_ro("unrealised_wrench", [](const Command &c) { return Vector6(c.unrealised_wrench); })
      .def_prop_ro("saturated",
                   [](const Command &c) { return std::vector<int>(c.saturated.begin(), c.saturated.end()); });

  nb::class_<Response>(m, "Response", "Actuation.respond's arrays.")
      .def(nb::init<>())
      .def_prop_ro("thrusts", [](const Response &r) { return VectorX(r.thrusts); })
      .def_prop_ro("fin_angles", [](const Response &r) { return VectorX(r.fin_angles); })
      .def_prop_ro("fin_wrenches", [](const Response &r) { return Matrix6x(r.fin_wrenches); })
      .def_prop_ro("tau", [](const Response &r) { return VectorX(r.tau); })
      .def_prop_ro("rate", [](const Response &r) { return VectorX(r.rate); });

  nb::class_<Allocator>(m, "Allocator", "An allocator of uvms_pin/actuation/allocation.py, native.")
      .def(
          "allocate",
          [](Allocator &allocator, const In &wrench, Command &out) {
            if (wrench.size() != 6 || !wrench.allFinite()) throw InputError("wrench", "must be 6 finite numbers");
            allocator.allocate(wrench, out);
          },
          nb::arg("wrench"), nb::arg("out"), "Fills out's thrusts, wrenches and saturated flags.");
  const auto limits = [](Matrix6x matrix, VectorX lower, VectorX upper, VectorX at_lower, VectorX at_upper,
                         std::vector<bool> active) {
    const long m = matrix.cols();
    if (lower.size() != m || upper.size() != m || at_lower.size() != m || at_upper.size() != m ||
        static_cast<long>(active.size()) != m)
      throw InputError("limits", "needs one entry per column of the matrix");
    return AllocatorLimits{std::move(matrix), std::move(lower), std::move(upper), std::move(at_lower),
                           std::move(at_upper), std::move(active)};
  };
  nb::class_<PseudoInverseAllocator, Allocator>(m, "PseudoInverseAllocator",
                                                "PseudoInverseClipping (scaled False), DirectionPreservingScaling.")
      .def("__init__",
           [limits](PseudoInverseAllocator *self, Matrix6x matrix, VectorX lower, VectorX upper, VectorX at_lower,
                    VectorX at_upper, std::vector<bool> active, RowMatrixX pseudo_inverse, bool scaled) {
             if (pseudo_inverse.rows() != matrix.cols() || pseudo_inverse.cols() != 6)
               throw InputError("pseudo_inverse", "must be (m, 6)");
             new (self) PseudoInverseAllocator(limits(matrix, lower, upper, at_lower, at_upper, active),
                                               std::move(pseudo_inverse), scaled);
           },
           nb::arg("matrix"), nb::arg("lower"), nb::arg("upper"), nb::arg("at_lower"), nb::arg("at_upper"),
           nb::arg("active"), nb::arg("pseudo_inverse"), nb::arg("scaled"));
  nb::class_<BoundedLeastSquaresAllocator, Allocator>(m, "BoundedLeastSquaresAllocator",
                                                      "BoundedLeastSquares, on ProxQP's C++ API.")
      .def("__init__",
           [limits](BoundedLeastSquaresAllocator *self, Matrix6x matrix, VectorX lower, VectorX upper,
                    VectorX at_lower, VectorX at_upper, std::vector<bool> active, RowMatrixX minimum_norm,
                    Vector6 weights, RowMatrixX weighted, RowMatrixX hessian, RowMatrixX range_basis,
                    RowMatrixX equality, double scale, bool unlimited, double eps_abs, double eps_rel,
                    long max_iter) {
             const long n = matrix.cols(), rank = range_basis.rows();
             if (minimum_norm.rows() != n || minimum_norm.cols() != 6 || weighted.rows() != 6 ||
                 weighted.cols() != n || hessian.rows() != n || hessian.cols() != n || range_basis.cols() != 6 ||
                 equality.rows() != rank || equality.cols() != n)
               throw InputError("arrays", "have shapes that do not fit the matrix");
             new (self) BoundedLeastSquaresAllocator(
                 limits(matrix, lower, upper, at_lower, at_upper, active),
                 BoundedLeastSquaresArrays{std::move(minimum_norm), weights, std::move(weighted), std::move(hessian),
                                           std::move(range_basis), std::move(equality), scale, unlimited, eps_abs,
                                           eps_rel, max_iter});
           },
           nb::arg("matrix"), nb::arg("lower"), nb::arg("upper"), nb::arg("at_lower"), nb::arg("at_upper"),
           nb::arg("active"), nb::arg("minimum_norm"), nb::arg("weights"), nb::arg("weighted"), nb::arg("hessian"),
           nb::arg("range_basis"), nb::arg("equality"), nb::arg("scale"), nb::arg("unlimited"), nb::arg("eps_abs"),
           nb::arg("eps_rel"), nb::arg("max_iter"));

  nb::class_<Actuation>(m, "Actuation", "pipeline.py's Actuation, native (cpp/actuation.hpp).")
      .def(nb::init<std::vector<ThrusterChain>, std::shared_ptr<Allocator>, Matrix6x, VectorX, std::vector<FinModel>,
                    FinAllocationConstants, Matrix6>(),
           nb::arg("thrusters"), nb::arg("allocator"), nb::arg("matrix"), nb::arg("effort_limits"), nb::arg("fins"),
           nb::arg("constants"), nb::arg("off_thrusters"))
      .def_prop_ro("state_size", &Actuation::state_size)
      .def_prop_ro("rotor_size", &Actuation::rotor_size)
      .def_prop_ro("n_thrusters", &Actuation::n_thrusters)
      .def_prop_ro("n_fins", &Actuation::n_fins)
      .def_prop_ro("nv", &Actuation::nv)
      .def(
          "command",
          [](Actuation &actuation, const In &tau, const In &state, const Vector6 &nu,
             const std::optional<RowMatrixX> &currents, Command &out) {
            actuation.command(tau, state, flow_of(actuation, nu, currents), out);
          },
          nb::arg("tau"), nb::arg("state"), nb::arg("nu"), nb::arg("currents").none(), nb::arg("out"),
          "Actuation.command(tau, state, flow=(nu, currents)); the state and flow are read with fins only.")
      .def(
          "respond",
          [](const Actuation &actuation, const In &state, const In &commands, const In &joint_torques,
             const In &fin_commands, const Vector6 &nu, const std::optional<RowMatrixX> &currents, Response &out) {
            actuation.respond(state, commands, joint_torques, fin_commands, flow_of(actuation, nu, currents), out);
          },
          nb::arg("state"), nb::arg("commands"), nb::arg("joint_torques"), nb::arg("fin_commands"), nb::arg("nu"),
          nb::arg("currents").none(), nb::arg("out"))
      .def(
          "respond_to",
          [](const Actuation &actuation, const In &state, const Command &command, const Vector6 &nu,
             const std::optional<RowMatrixX> &currents, Response &out) {
            actuation.respond(state, command, flow_of(actuation, nu, currents), out);
          },
          nb::arg("state"), nb::arg("command"), nb::arg("nu"), nb::arg("currents").none(), nb::arg("out"),
          "respond to a Command's commands, torques and fin commands.")
      .def(
          "fin_effectiveness",
          [](const Actuation &actuation, const VectorX &angles, const Vector6 &nu,
             const std::optional<RowMatrixX> &currents) {
            if (angles.size() != actuation.n_fins()) throw InputError("angles", "needs one angle per fin");
            Matrix6x out;
            actuation.fin_effectiveness(angles, flow_of(actuation, nu, currents), out);
            return out;
          },
          nb::arg("angles"), nb::arg("nu"), nb::arg("currents").none(), "fin_effectiveness (6, k).")
      .def("saturates", &Actuation::saturates, nb::arg("commands"))
      .def(
          "steady_state",
          [](const Actuation &actuation, const In &commands) {
            VectorX out;
            actuation.steady_state(commands, out);
            return out;
          },
          nb::arg("commands"));
}

}  // namespace uvms_native
