// One concern: the Python module uvms_pin._native (nanobind). Its Python boundary, which checks and
// converts what it is given and raises uvms_pin's errors, is uvms_pin/native.py.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "plant.hpp"
#include "regions.hpp"

namespace nb = nanobind;
using namespace uvms_native;

namespace uvms_native {
void bind_plant(nb::module_ &m, nb::class_<Plant> &plant);  // bind_plant.cpp: currents, calls in them, J
void bind_actuation(nb::module_ &m);                         // bind_actuation.cpp: thrusters, allocators
}
void bind_loop(nb::module_ &m);      // bind_loop.cpp: the closed loop, DOP853, a run
void bind_callback(nb::module_ &m);  // bind_callback.cpp: the loop under a Python controller

namespace {

template <int... Shape>
using Array = nb::ndarray<const double, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;
using Rows3 = Array<-1, 3>;
using Rows33 = Array<-1, 3, 3>;
using Out = nb::DRef<Eigen::VectorXd>;
using OutMatrix = nb::DRef<RowMatrixX>;

template <typename Value, typename Target>
void write(const Value &value, Target &out) {
  if (out.rows() != value.rows() || out.cols() != value.cols())
    throw InputError("out", "has the wrong shape for the result");
  out = value;
}

template <typename Fixed, typename Source>
std::vector<Fixed> rows(const Source &array) {
  std::vector<Fixed> out(array.shape(0));
  for (std::size_t b = 0; b < out.size(); ++b)
    out[b] = Eigen::Map<const Fixed>(array.data() + b * Fixed::SizeAtCompileTime);  // Matrix6 is row-major
  return out;
}

FluidModel fluid_model(Array<-1, 6, 6> block_added_mass, nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig,
                       nb::device::cpu> body_block, Array<-1, 6, 6> body_transform,
                       Array<-1, 6, 6> body_added_mass, Array<-1, 6, 6> body_linear_damping,
                       Array<-1, 6> body_quadratic_damping, Array<-1> body_displaced_mass,
                       Array<-1, 3> body_buoyancy_centre, Array<-1, 6, 6> body_forward_damping) {
  FluidModel fluid;
  fluid.block_added_mass = rows<Matrix6>(block_added_mass);
  fluid.body_block.assign(body_block.data(), body_block.data() + body_block.shape(0));
  fluid.body_transform = rows<Matrix6>(body_transform);
  fluid.body_added_mass = rows<Matrix6>(body_added_mass);
  fluid.body_linear_damping = rows<Matrix6>(body_linear_damping);
  fluid.body_quadratic_damping = rows<Vector6>(body_quadratic_damping);
  fluid.body_displaced_mass.assign(body_displaced_mass.data(), body_displaced_mass.data() + body_displaced_mass.shape(0));
  fluid.body_buoyancy_centre = rows<Vector3>(body_buoyancy_centre);
  fluid.body_forward_damping = rows<Matrix6>(body_forward_damping);
  return fluid;
}

using Int64s = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

QuadraticStack quadratic_stack(Array<-1, 6, 6> A, Array<-1, 6> b, Array<-1, 6> c, Array<-1> d, Array<-1> gain,
                               Int64s shape) {
  const std::size_t m = A.shape(0);
  if (b.shape(0) != m || c.shape(0) != m || d.shape(0) != m || gain.shape(0) != m || shape.shape(0) != m)
    throw InputError("QuadraticStack", "needs one entry of each array per objective");
  QuadraticStack stack;
  stack.A = rows<Matrix6>(A);
  stack.b = rows<Vector6>(b);
  stack.c = rows<Vector6>(c);
  stack.d.assign(d.data(), d.data() + m);
  stack.gain.assign(gain.data(), gain.data() + m);
  stack.shape.assign(shape.data(), shape.data() + m);
  return stack;
}

FlowView flow_view(const Plant &plant, const Rows3 &velocity, const Rows3 &time_rate, const Rows33 &gradient) {
  plant.check_flow_rows(static_cast<long>(velocity.shape(0)), static_cast<long>(time_rate.shape(0)),
                        static_cast<long>(gradient.shape(0)));
  return FlowView{velocity.data(), time_rate.data(), gradient.data()};
}

}  // namespace

NB_MODULE(_native, m) {
  m.doc() = "uvms-pin's native core: the hydrodynamic multibody plant on Pinocchio's C++ API (cpp/).";
  nb::exception<InputError>(m, "InputError", PyExc_ValueError);

  nb::class_<FluidModel>(m, "FluidModel", "The arrays of uvms_pin.kernels.FluidModel, copied.")
      .def("__init__",
           [](FluidModel *self, Array<-1, 6, 6> a, nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig,
                                                               nb::device::cpu> b,
              Array<-1, 6, 6> c, Array<-1, 6, 6> d, Array<-1, 6, 6> e, Array<-1, 6> f, Array<-1> g,
              Array<-1, 3> h, Array<-1, 6, 6> i) { new (self) FluidModel(fluid_model(a, b, c, d, e, f, g, h, i)); },
           nb::arg("block_added_mass"), nb::arg("body_block"), nb::arg("body_transform"), nb::arg("body_added_mass"),
           nb::arg("body_linear_damping"), nb::arg("body_quadratic_damping"), nb::arg("body_displaced_mass"),
           nb::arg("body_buoyancy_centre"), nb::arg("body_forward_damping"));

  nb::class_<QuadraticStack>(m, "QuadraticStack", "The arrays of uvms_pin.kernels.QuadraticStack, copied.")
      .def("__init__",
           [](QuadraticStack *self, Array<-1, 6, 6> A, Array<-1, 6> b, Array<-1, 6> c, Array<-1> d, Array<-1> gain,
              Int64s shape) { new (self) QuadraticStack(quadratic_stack(A, b, c, d, gain, shape)); },
           nb::arg("A"), nb::arg("b"), nb::arg("c"), nb::arg("d"), nb::arg("gain"), nb::arg("shape"));

  m.def("region_control", &region_control, nb::arg("zeta"), nb::arg("J"), nb::arg("eta"), nb::arg("p_e"),
        nb::arg("damping"), nb::arg("compensation"), nb::arg("vehicle"), nb::arg("end_effector"),
        nb::arg("extra_gradient"), nb::arg("tau"),
        "tau of eq. (23) into `tau`, as uvms_pin.kernels.potentials.region_control computes it (cpp/regions.cpp).");

  nb::class_<Plant> plant(m, "Plant", "The plant of eq. (6): M, n, g and the forward dynamics (cpp/plant.hpp).");
  bind_plant(m, plant);
  bind_actuation(m);
  plant.def("__init__",
           [](Plant *self, nb::bytes model, nb::bytes fluid_model, std::vector<int> joints, const FluidModel &fluid,
              double quaternion_tolerance, double position_limit) {
             new (self) Plant(std::string(model.c_str(), model.size()),
                              std::string(fluid_model.c_str(), fluid_model.size()), std::move(joints), fluid,
                              quaternion_tolerance, position_limit);
           },
           nb::arg("model"), nb::arg("fluid_model"), nb::arg("joints"), nb::arg("fluid"),
           nb::arg("quaternion_tolerance"), nb::arg("position_limit"))
      .def_prop_ro("nq", &Plant::nq)
      .def_prop_ro("nv", &Plant::nv)
      .def_prop_ro("n_bodies", &Plant::n_bodies)
      // Each call writes its result into `out`, an array the caller made: creating a numpy array here
      // costs more than numpy.empty does.
      .def("forward_dynamics",
           [](Plant &plant, const In &q, const In &zeta, const In &tau, Out out) {
             write(plant.forward_dynamics(q, zeta, tau, nullptr), out);
           },
           nb::arg("q"), nb::arg("zeta"), nb::arg("tau"), nb::arg("out"))
      .def("forward_dynamics_in_flow",
           [](Plant &plant, const In &q, const In &zeta, const In &tau, const Rows3 &velocity, const Rows3 &time_rate,
              const Rows33 &gradient, Out out) {
             const FlowView flow = flow_view(plant, velocity, time_rate, gradient);
             write(plant.forward_dynamics(q, zeta, tau, &flow), out);
           },
           nb::arg("q"), nb::arg("zeta"), nb::arg("tau"), nb::arg("velocity"), nb::arg("time_rate"),
           nb::arg("gradient"), nb::arg("out"))
      .def("mass_matrix", [](Plant &plant, const In &q, OutMatrix out) { write(plant.mass_matrix(q), out); },
           nb::arg("q"), nb::arg("out"))
      .def("bias_forces",
           [](Plant &plant, const In &q, const In &zeta, Out out) { write(plant.bias_forces(q, zeta, nullptr), out); },
           nb::arg("q"), nb::arg("zeta"), nb::arg("out"))
      .def("bias_forces_in_flow",
           [](Plant &plant, const In &q, const In &zeta, const Rows3 &velocity, const Rows3 &time_rate,
              const Rows33 &gradient, Out out) {
             const FlowView flow = flow_view(plant, velocity, time_rate, gradient);
             write(plant.bias_forces(q, zeta, &flow), out);
           },
           nb::arg("q"), nb::arg("zeta"), nb::arg("velocity"), nb::arg("time_rate"), nb::arg("gradient"),
           nb::arg("out"))
      .def("gravity", [](Plant &plant, const In &q, Out out) { write(plant.gravity(q), out); }, nb::arg("q"),
           nb::arg("out"));
  bind_loop(m);
  bind_callback(m);  // after bind_loop: its loop is a Loop
}
