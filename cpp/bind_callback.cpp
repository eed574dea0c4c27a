// One concern: the Python class of the loop under a Python controller (cpp/callback_loop.hpp), added to
// uvms_pin._native by bind_callback. Its Python boundary is uvms_pin/simulation/native_terms.py: it holds
// views of the loop's Evaluation (made once) and the law the loop calls.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include "callback_loop.hpp"
#include "currents.hpp"

namespace nb = nanobind;
using namespace uvms_native;

namespace {

using View = nb::ndarray<nb::numpy, double>;

// A numpy array over `values` (a vector, or a row-major matrix), alive as long as `owner` (the loop).
template <typename Values>
View view(Values &values, nb::handle owner) {
  if constexpr (Values::ColsAtCompileTime == 1) {
    const std::size_t shape[1] = {static_cast<std::size_t>(values.size())};
    return View(values.data(), 1, shape, owner);
  } else {
    const std::size_t shape[2] = {static_cast<std::size_t>(values.rows()), static_cast<std::size_t>(values.cols())};
    return View(values.data(), 2, shape, owner);
  }
}

// The loop's law: the Python callable `law(phase)`, called with the GIL (a run releases it, cpp/run.cpp's
// binding); what it raises goes through the loop and the run as nb::python_error, and out of the run as itself.
CallbackLoop::Law python_law(nb::callable law) {
  return [law = std::move(law)](Phase phase, double t) {
    nb::gil_scoped_acquire gil;
    law(static_cast<int>(phase), t);
  };
}

}  // namespace

void bind_callback(nb::module_ &m) {
  nb::class_<CallbackLoop, Loop>(m, "CallbackLoop",
                                 "The closed loop under a Python controller's law (cpp/callback_loop.hpp).")
      .def("__init__",
           [](CallbackLoop *self, Plant &plant, int end_effector_frame, const In &q_ref, Eigen::Index state_size,
              Eigen::Index conditions, nb::callable law, const Current *current, Actuation *actuation) {
             new (self) CallbackLoop(plant, end_effector_frame, q_ref, state_size, conditions,
                                     python_law(std::move(law)), current, actuation);
           },
           nb::arg("plant"), nb::arg("end_effector_frame"), nb::arg("q_ref"), nb::arg("state_size"),
           nb::arg("conditions"), nb::arg("law"), nb::arg("current").none() = nullptr,
           nb::arg("actuation").none() = nullptr, nb::keep_alive<1, 2>(), nb::keep_alive<1, 8>(),
           nb::keep_alive<1, 9>())
      .def(
          "views",
          [](nb::handle self) {
            Evaluation &e = nb::cast<CallbackLoop &>(self).evaluation();
            nb::dict out;
            out["y"] = view(e.y, self);
            out["q_zeta"] = view(e.q_zeta, self);
            out["state"] = view(e.state, self);
            out["task"] = view(e.task_values, self);
            out["M"] = view(e.M, self);
            out["n"] = view(e.n, self);
            out["g"] = view(e.g, self);
            out["mass_rate"] = view(e.mass_rate, self);
            out["tau"] = view(e.tau, self);
            out["state_rate"] = view(e.state_rate, self);
            out["applied"] = view(e.applied, self);
            out["values"] = view(e.values, self);
            return out;
          },
          "The Evaluation's arrays (cpp/callback_loop.hpp) as numpy arrays over the loop's memory, by name.");
}
