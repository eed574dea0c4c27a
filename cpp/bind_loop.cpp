// One concern: the Python classes of the native closed loop (cpp/loop.hpp), added to uvms_pin._native by
// bind_loop. Their Python boundary is uvms_pin/simulation/native_loop.py.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/vector.h>

#include "actuation.hpp"
#include "currents.hpp"
#include "dop853.hpp"
#include "loop.hpp"
#include "root.hpp"
#include "run.hpp"

namespace nb = nanobind;
using namespace uvms_native;

namespace {

using Out = nb::DRef<Eigen::VectorXd>;
using Int64s = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

std::vector<double> values(const In &array) { return std::vector<double>(array.data(), array.data() + array.size()); }

std::vector<Eigen::Index> indices(const Int64s &array) {
  return std::vector<Eigen::Index>(array.data(), array.data() + array.shape(0));
}

RegionLaw region_law(const QuadraticStack &vehicle, const QuadraticStack &end_effector, const In &damping,
                     bool compensate, bool attitude, const In &integral_gain, double integral_limit, Int64s box_q,
                     Int64s box_v, const In &center, const In &half_width, const In &lower, const In &upper,
                     double box_gain, std::int64_t box_shape) {
  RegionLaw law;
  law.vehicle = vehicle;
  law.end_effector = end_effector;
  law.damping = damping;
  law.compensate = compensate;
  law.attitude = attitude;
  if (integral_gain.size() != 0 && integral_gain.size() != 12)
    throw InputError("integral_gain", "must have 12 entries, or none without integral action");
  law.integral = integral_gain.size() == 12;
  if (law.integral) law.integral_gain = integral_gain;
  law.integral_limit = integral_limit;
  law.box.q_index = indices(box_q);
  law.box.v_index = indices(box_v);
  law.box.center = values(center);
  law.box.half_width = values(half_width);
  law.box.lower = values(lower);
  law.box.upper = values(upper);
  for (std::size_t i = 0; i < law.box.center.size(); ++i)
    law.box.two_sided.push_back(std::isfinite(law.box.lower[i]) && std::isfinite(law.box.upper[i]));
  law.box.gain = box_gain;
  law.box.shape = box_shape;
  law.joint_box = !law.box.q_index.empty();
  return law;
}

using Matrix = nb::DRef<const RowMatrixX>;

Tableau tableau(Matrix A, const In &B, const In &C, Matrix D, const In &E3, const In &E5) {
  return Tableau{RowMatrixX(A), RowMatrixX(D), B, C, E3, E5};
}

// The rows of a run's series as a (rows, columns) array.
RowMatrixX table(const std::vector<double> &values, Eigen::Index rows) {
  const Eigen::Index columns = rows == 0 ? 0 : static_cast<Eigen::Index>(values.size()) / rows;
  return Eigen::Map<const RowMatrixX>(values.data(), rows, columns);
}

nb::dict run_result(RunResult &&result) {
  const auto n = static_cast<Eigen::Index>(result.t.size());
  nb::dict out;
  out["status"] = static_cast<int>(result.status);
  out["t_end"] = result.t_end;
  out["y_end"] = result.y_end;
  out["rest_time"] = result.rest_time;
  out["entry"] = result.entry;
  out["n_rhs"] = result.n_rhs;
  out["t"] = VectorX(Eigen::Map<const VectorX>(result.t.data(), n));
  out["V"] = VectorX(Eigen::Map<const VectorX>(result.V.data(), n));
  for (const auto &[name, values] : {std::pair{"q", &result.q}, std::pair{"states", &result.states},
                                     std::pair{"eta", &result.eta}, std::pair{"p_e", &result.p_e},
                                     std::pair{"tau", &result.tau}, std::pair{"monitors", &result.monitors},
                                     std::pair{"actuators", &result.actuators}})
    out[name] = table(*values, n);
  return out;
}

void check_size(const In &value, Eigen::Index size, const char *field) {
  if (value.size() != size) throw InputError(field, "has the wrong number of entries");
}

}  // namespace

void bind_loop(nb::module_ &m) {
  nb::class_<RegionLaw>(m, "RegionLaw", "The fixed parameters of a RegionController (cpp/loop.hpp).")
      .def("__init__",
           [](RegionLaw *self, const QuadraticStack &vehicle, const QuadraticStack &end_effector, const In &damping,
              bool compensate, bool attitude, const In &integral_gain, double integral_limit, Int64s box_q,
              Int64s box_v, const In &center, const In &half_width, const In &lower, const In &upper,
              double box_gain, std::int64_t box_shape) {
             new (self) RegionLaw(region_law(vehicle, end_effector, damping, compensate, attitude, integral_gain,
                                             integral_limit, box_q, box_v, center, half_width, lower, upper,
                                             box_gain, box_shape));
           },
           nb::arg("vehicle"), nb::arg("end_effector"), nb::arg("damping"), nb::arg("compensate"),
           nb::arg("attitude"), nb::arg("integral_gain"), nb::arg("integral_limit"), nb::arg("box_q"),
           nb::arg("box_v"), nb::arg("box_center"), nb::arg("box_half_width"), nb::arg("box_lower"),
           nb::arg("box_upper"), nb::arg("box_gain"), nb::arg("box_shape"));

  nb::class_<Loop>(m, "Loop", "What a run integrates and records: the plant under a law (cpp/loop.hpp).")
      .def_prop_ro("size", &Loop::size)
      .def_rw("n_rhs", &Loop::n_rhs)
      .def_prop_rw(
          "q_ref", [](const Loop &loop) { return VectorX(loop.q_ref()); },
          [](Loop &loop, const In &q_ref) {
            check_size(q_ref, loop.nq(), "q_ref");
            loop.set_q_ref(q_ref);
          })
      .def("rhs",
           [](Loop &loop, double t, const In &y, Out out) {
             check_size(y, loop.size(), "y");
             check_size(out, loop.size(), "out");
             loop.rhs(t, y.data(), out.data());
           },
           nb::arg("t"), nb::arg("y"), nb::arg("out"), "dy/dt at (t, y) into `out`.")
      .def("configuration",
           [](const Loop &loop, const In &y) {
             check_size(y, loop.size(), "y");
             VectorX q(loop.nq());
             loop.configuration(y.data(), q);
             return q;
           },
           nb::arg("y"), "The configuration (nq,) of the state y.");

  nb::class_<ClosedLoop, Loop>(m, "ClosedLoop", "The closed loop under the region controller (cpp/loop.hpp).")
      .def(nb::init<Plant &, RegionLaw, int, const In &, Plant *, const Current *, Actuation *>(), nb::arg("plant"),
           nb::arg("law"), nb::arg("end_effector_frame"), nb::arg("q_ref"), nb::arg("compensator").none() = nullptr,
           nb::arg("current").none() = nullptr, nb::arg("actuation").none() = nullptr, nb::keep_alive<1, 2>(),
           nb::keep_alive<1, 6>(), nb::keep_alive<1, 7>(), nb::keep_alive<1, 8>());

  nb::class_<Tableau>(m, "Tableau", "Hairer's DOP853 coefficients (cpp/dop853.hpp).")
      .def("__init__",
           [](Tableau *self, Matrix A, const In &B, const In &C, Matrix D, const In &E3, const In &E5) {
             new (self) Tableau(tableau(A, B, C, D, E3, E5));
           },
           nb::arg("A"), nb::arg("B"), nb::arg("C"), nb::arg("D"), nb::arg("E3"), nb::arg("E5"));

  nb::class_<Dop853>(m, "Dop853", "The DOP853 integrator over a native closed loop, step by step (cpp/dop853.hpp).")
      .def(nb::init<Loop &, Tableau, double, double>(), nb::arg("loop"), nb::arg("tableau"), nb::arg("rtol"),
           nb::arg("atol"), nb::keep_alive<1, 2>())
      .def("start", &Dop853::start, nb::arg("t0"), nb::arg("y0"), nb::arg("t_bound"))
      .def("step", [](Dop853 &solver) { return static_cast<int>(solver.step()); },
           "One accepted step: 0 stepped, 1 reached t_bound, 2 the step became too small.")
      .def_ro("t", &Dop853::t)
      .def_ro("t_old", &Dop853::t_old)
      .def_prop_ro("h_abs", &Dop853::h_abs)
      .def_prop_ro("f", [](const Dop853 &solver) { return VectorX(solver.f); })
      .def_prop_ro("y", [](const Dop853 &solver) { return VectorX(solver.y); })
      .def("dense",
           [](Dop853 &solver, double t) {
             VectorX out(solver.y.size());
             solver.dense(t, out.data());
             return out;
           },
           nb::arg("t"), "y at t_old <= t <= t, from the last step's interpolant.");

  m.def(
      "run",
      [](Loop &loop, const Tableau &tableau, double t_final, double rtol, double atol, double rest_speed,
         double max_speed, double rebase_angle, double entry_margin, std::vector<double> samples,
         std::vector<int> points, std::vector<double> signs, std::vector<std::vector<Eigen::Index>> objectives,
         const QuadraticStack &vehicle_boundary, const QuadraticStack &end_effector_boundary,
         std::vector<double> entry, long check_every, const In &y0, nb::callable check) {
        if (points.size() != signs.size() || points.size() != objectives.size())
          throw InputError("regions", "needs a point, a sign and objectives per region");
        RunSpec spec{t_final, rtol, atol, rest_speed, max_speed, rebase_angle, entry_margin,
                     std::move(samples), {}, {vehicle_boundary, end_effector_boundary}, std::move(entry),
                     check_every};
        for (std::size_t i = 0; i < points.size(); ++i) spec.regions.push_back({points[i], signs[i], objectives[i]});
        // the run lets other Python threads go (a sweep's workers), and takes the GIL back to call check(),
        // after Python's signal handlers (Ctrl-C) have run
        const VectorX start = y0;
        const auto checked = [&check](double t) {
          nb::gil_scoped_acquire gil;
          if (PyErr_CheckSignals() != 0) throw nb::python_error();
          return nb::cast<bool>(check(t));
        };
        RunResult result;
        {
          nb::gil_scoped_release released;
          result = run(loop, tableau, std::move(spec), start, checked);
        }
        return run_result(std::move(result));
      },
      nb::arg("loop"), nb::arg("tableau"), nb::arg("t_final"), nb::arg("rtol"), nb::arg("atol"),
      nb::arg("rest_speed"), nb::arg("max_speed"), nb::arg("rebase_angle"), nb::arg("entry_margin"),
      nb::arg("samples"), nb::arg("points"), nb::arg("signs"), nb::arg("objectives"), nb::arg("vehicle_boundary"),
      nb::arg("end_effector_boundary"), nb::arg("entry"),
      nb::arg("check_every"), nb::arg("y0"), nb::arg("check"),
      "A whole run of the native loop (cpp/run.hpp): a dict of its samples' series, events and end.");
  m.def("bracketed_root", &bracketed_root, nb::arg("f"), nb::arg("a"), nb::arg("b"), nb::arg("fa"), nb::arg("fb"),
        "A root of f on [a, b], f(a) = fa and f(b) = fb of opposite signs, to solve_ivp's event tolerance "
        "(cpp/root.hpp): the event location of a native run.");
}
