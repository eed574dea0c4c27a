// One concern: the Python bindings of the native currents (currents.hpp) and of the plant's calls in them, its
// body centres and its task Jacobian; bindings.cpp registers the module and the plant itself.
#include <cstring>
#include <memory>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/vector.h>

#include "currents.hpp"
#include "plant.hpp"

namespace nb = nanobind;

namespace uvms_native {

namespace {

template <int... Shape>
using Array = nb::ndarray<const double, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;
template <int... Shape>
using OutArray = nb::ndarray<double, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;
using Out = nb::DRef<Eigen::VectorXd>;
using OutMatrix = nb::DRef<RowMatrixX>;

std::vector<double> values(const Array<-1> &array) { return {array.data(), array.data() + array.shape(0)}; }

std::vector<Vector3> points(const Array<-1, 3> &array) {
  std::vector<Vector3> out(array.shape(0));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = Eigen::Map<const Vector3>(array.data() + 3 * i);
  return out;
}

template <typename Value, typename Target>
void write(const Value &value, Target &out) {
  if (out.rows() != value.rows() || out.cols() != value.cols())
    throw InputError("out", "has the wrong shape for the result");
  out = value;
}

void copy_rows(const RowMatrixX &rows, double *out, std::size_t size) {
  if (static_cast<std::size_t>(rows.size()) != size) throw InputError("out", "has the wrong shape for the rows");
  std::memcpy(out, rows.data(), size * sizeof(double));
}

}  // namespace

void bind_plant(nb::module_ &m, nb::class_<Plant> &plant) {
  nb::class_<Current>(m, "Current", "A native current (cpp/currents.hpp), made by uvms_pin.native.native_current.")
      .def_prop_ro("uniform", &Current::uniform)
      .def(
          "rows",
          [](const Current &current, double t, const Array<-1, 3> &centres, OutArray<-1, 3> velocity,
             OutArray<-1, 3> time_rate, OutArray<-1, 3, 3> gradient) {
            FlowRows rows;
            current.rows(t, points(centres), rows);
            copy_rows(rows.velocity, velocity.data(), velocity.size());
            copy_rows(rows.time_rate, time_rate.data(), time_rate.size());
            copy_rows(rows.gradient, gradient.data(), gradient.size());
          },
          nb::arg("t"), nb::arg("centres"), nb::arg("velocity"), nb::arg("time_rate"), nb::arg("gradient"),
          "The velocity (m, 3), time rate (m, 3) and gradient (m, 3, 3) at time t and the centres (m, 3), into the "
          "three arrays given.");
  nb::class_<UniformCurrent, Current>(m, "UniformCurrent", "uvms_pin.currents.Uniform, native.")
      .def("__init__",
           [](UniformCurrent *self, const Array<-1> &times, const Array<-1, 3> &velocities) {
             new (self) UniformCurrent(values(times), points(velocities));
           },
           nb::arg("times"), nb::arg("velocities"));
  nb::class_<ProfileCurrent, Current>(m, "ProfileCurrent", "uvms_pin.currents.Profile, native.")
      .def("__init__",
           [](ProfileCurrent *self, const Array<-1> &depths, const Array<-1, 3> &velocities) {
             new (self) ProfileCurrent(values(depths), points(velocities));
           },
           nb::arg("depths"), nb::arg("velocities"));
  nb::class_<GaussMarkovCurrent, Current>(m, "GaussMarkovCurrent", "uvms_pin.currents.GaussMarkov, native.")
      .def("__init__",
           [](GaussMarkovCurrent *self, const Array<-1> &times, const Array<-1, 4, 3> &cubics, const Array<3> &last) {
             GaussMarkovCurrent::Cubics pieces(cubics.shape(0));
             for (std::size_t i = 0; i < pieces.size(); ++i)
               pieces[i] = Eigen::Map<const Eigen::Matrix<double, 4, 3, Eigen::RowMajor>>(cubics.data() + 12 * i);
             new (self) GaussMarkovCurrent(values(times), std::move(pieces), Eigen::Map<const Vector3>(last.data()));
           },
           nb::arg("times"), nb::arg("cubics"), nb::arg("last"));
  nb::class_<SumCurrent, Current>(m, "SumCurrent", "uvms_pin.currents.Sum of native currents.")
      .def("__init__",
           [](SumCurrent *self, const std::vector<std::shared_ptr<Current>> &parts) {
             new (self) SumCurrent({parts.begin(), parts.end()});
           },
           nb::arg("parts"));

  plant
      .def("forward_dynamics_in_current",
           [](Plant &plant, const In &q, const In &zeta, const In &tau, const Current &current, double t, Out out) {
             write(plant.forward_dynamics(q, zeta, tau, current, t), out);
           },
           nb::arg("q"), nb::arg("zeta"), nb::arg("tau"), nb::arg("current"), nb::arg("t"), nb::arg("out"))
      .def("bias_forces_in_current",
           [](Plant &plant, const In &q, const In &zeta, const Current &current, double t, Out out) {
             write(plant.bias_forces(q, zeta, current, t), out);
           },
           nb::arg("q"), nb::arg("zeta"), nb::arg("current"), nb::arg("t"), nb::arg("out"))
      .def("body_centres",
           [](Plant &plant, const In &q, OutArray<-1, 3> out) {
             const std::vector<Vector3> &centres = plant.body_centres(q);
             if (out.shape(0) != centres.size()) throw InputError("out", "needs one row per hydrodynamic body");
             for (std::size_t b = 0; b < centres.size(); ++b)
               Eigen::Map<Vector3>(out.data() + 3 * b) = centres[b];
           },
           nb::arg("q"), nb::arg("out"))
      .def("task_jacobian",
           [](Plant &plant, const In &q, int frame, OutMatrix out) { write(plant.task_jacobian(q, frame), out); },
           nb::arg("q"), nb::arg("frame"), nb::arg("out"));
}

}  // namespace uvms_native
