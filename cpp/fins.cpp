// One concern: the fins (actuation.hpp), as uvms_pin/actuation/fin.py computes them (numpy's operations, in
// their order): the lift-drag models, a fin's flow, wrench and its rate in the angle, and pipeline.py's
// Actuation.fin_flow and the fins' columns of B(q, zeta).
#include <algorithm>
#include <cmath>
#include <tuple>

#include "actuation.hpp"
#include "pinocchio/spatial/explog.hpp"

namespace uvms_native {

namespace {

const Vector3 UNIT_Z(0.0, 0.0, 1.0);

// fin._unit: the vector over its length, zero for a zero vector
Vector3 unit(const Vector3 &v) {
  const double length = v.norm();
  return length > 0 ? Vector3(v / length) : Vector3::Zero();
}

// fin._cross, component by component
Vector3 cross(const Vector3 &a, const Vector3 &b) {
  return Vector3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

// fin._folded: moved by half turns into [-pi/2, pi/2]
double folded(double angle) {
  while (std::abs(angle) > 0.5 * M_PI) angle = angle > 0 ? angle - M_PI : angle + M_PI;
  return angle;
}

double clip(double x, double low, double high) { return std::min(std::max(x, low), high); }  // numpy.clip

// Fin._in_plane's second half: the body-frame velocity in the lift-drag plane of the fin frame R (fin frame)
Vector3 in_plane(const Matrix3 &R, const Vector3 &velocity) {
  const Vector3 local = R.transpose() * velocity;
  return local - local[2] * UNIT_Z;
}

}  // namespace

// -- LiftDrag ----------------------------------------------------------------------------------------
double LiftDragModel::angle_of_attack(const Vector3 &v) const {
  const double alpha = folded(std::atan2(v[1], v[0]));
  return kind == TwoLines ? folded(alpha + parameters[2]) : alpha;  // TwoLinesLiftDrag: + a0, folded again
}

std::pair<double, double> LiftDragModel::lift_range() const {
  if (kind == Quadratic) return {-0.5 * M_PI, 0.5 * M_PI};  // LiftDrag.lift_range: the whole folded range
  // TwoLinesLiftDrag.lift_range: +-alpha_stall, or the fold where the slope beyond stall still rises
  const double stall = parameters[3], cla = parameters[4], cla_stall = parameters[5], cda_stall = parameters[7];
  const bool above = cla_stall * cla > 0, below = cda_stall * cla > 0;
  return {below ? -0.5 * M_PI : -stall, above ? 0.5 * M_PI : stall};
}

std::array<double, 6> LiftDragModel::magnitudes(double alpha, double speed) const {
  const std::vector<double> &p = parameters;
  if (kind == Quadratic) {  // QuadraticLiftDrag.magnitudes
    const double lift_per_alpha = p[0] * speed * speed, drag_per_alpha2 = p[1] * speed * speed;
    return {lift_per_alpha * alpha,      drag_per_alpha2 * alpha * alpha, lift_per_alpha,
            2.0 * p[0] * alpha * speed, 2.0 * drag_per_alpha2 * alpha,   2.0 * p[1] * alpha * alpha * speed};
  }
  // TwoLinesLiftDrag.coefficients, with upstream's cda_stall in the lift below -alpha_stall (fin.py)
  const double area = p[0], rho = p[1], stall = p[3], cla = p[4], cla_stall = p[5], cda = p[6], cda_stall = p[7];
  double c_lift, c_drag, slope_lift, slope_drag;
  if (alpha > stall) {
    const double beyond = alpha - stall;
    c_lift = cla * stall + cla_stall * beyond;
    c_drag = cda * stall + cda_stall * beyond;
    slope_lift = cla_stall;
    slope_drag = cda_stall;
  } else if (alpha < -stall) {
    const double beyond = alpha + stall;
    c_lift = -cla * stall + cda_stall * beyond;
    c_drag = -cda * stall + cda_stall * beyond;
    slope_lift = cda_stall;
    slope_drag = cda_stall;
  } else {
    c_lift = cla * alpha;
    c_drag = cda * alpha;
    slope_lift = cla;
    slope_drag = cda;
  }
  const double pressure_area = 0.5 * rho * speed * speed * area, per_speed = rho * speed * area;
  return {c_lift * pressure_area,     c_drag * pressure_area, slope_lift * pressure_area,
          c_lift * per_speed,         slope_drag * pressure_area, c_drag * per_speed};
}

Vector3 LiftDragModel::force(const Vector3 &v) const {
  const std::array<double, 6> m = magnitudes(angle_of_attack(v), v.norm());
  return m[0] * unit(-cross(UNIT_Z, v)) + m[1] * unit(-v);
}

Matrix3 LiftDragModel::force_jacobian(const Vector3 &v) const {
  const double speed = v.norm();
  if (speed == 0) return Matrix3::Zero();
  const std::array<double, 6> m = magnitudes(angle_of_attack(v), speed);
  const Vector3 e_lift = unit(-cross(UNIT_Z, v)), e_drag = -v / speed;
  const Vector3 along_angle = (m[2] + m[1]) * e_lift + (m[4] - m[0]) * e_drag;
  const Vector3 along_speed = m[3] * e_lift + m[5] * e_drag;
  return Matrix3(-(along_angle * e_lift.transpose()) / speed) - along_speed * e_drag.transpose();
}

// -- Fin ---------------------------------------------------------------------------------------------
double FinModel::dynamics_input(double command) const { return clip(command, lower, upper); }

double FinModel::command_for(double angle) const {
  return dynamics_input(dynamics.steady_input(clip(angle, lower, upper)));
}

Matrix3 FinModel::frame_rotation(double angle) const {
  return rotation * pinocchio::exp3(Vector3(angle * axis));
}

Vector3 FinModel::velocity_through_water(const Vector6 &nu, const Vector3 &current) const {
  return Vector3(nu.head<3>() + cross(nu.tail<3>(), position)) - current;
}

double FinModel::angle_of_attack(double angle, const Vector3 &velocity) const {
  return lift_drag.angle_of_attack(in_plane(frame_rotation(angle), velocity));
}

std::pair<double, double> FinModel::allocation_range(double angle, const Vector3 &velocity) const {
  // Fin.allocation_range: the angle of attack turns by -a_z per radian of fin angle
  const double turn = -axis[2];
  if (turn == 0.0) return {lower, upper};
  const double alpha = angle_of_attack(angle, velocity);
  const std::pair<double, double> rising = lift_drag.lift_range();
  const double first = angle + (rising.first - alpha) / turn, second = angle + (rising.second - alpha) / turn;
  const double low = std::min(first, second), high = std::max(first, second);  // sorted
  return {std::max(lower, std::min(low, angle)), std::min(upper, std::max(high, angle))};
}

Vector6 FinModel::wrench(double angle, const Vector3 &velocity) const {
  // Fin._in_plane, then the force in the body frame at the fin, moved to the body origin
  const Matrix3 R = frame_rotation(angle);
  const Vector3 force = R * lift_drag.force(in_plane(R, velocity));
  Vector6 out;
  out << force, cross(position, force);
  return out;
}

Vector6 FinModel::wrench_rate(double angle, const Vector3 &velocity) const {
  // Fin.wrench_rate: dF/d delta = R (a x F_L + J P (w_L x a))
  const Matrix3 R = frame_rotation(angle);
  const Vector3 local = R.transpose() * velocity;
  const Vector3 in_plane = local - local[2] * UNIT_Z;
  Vector3 turn = cross(local, axis);
  turn[2] = 0.0;
  const Vector3 local_force = lift_drag.force(in_plane);
  const Vector3 rate = R * Vector3(cross(axis, local_force) + lift_drag.force_jacobian(in_plane) * turn);
  Vector6 out;
  out << rate, cross(position, rate);
  return out;
}

// -- pipeline.py's Actuation: the fins' flow and columns ---------------------------------------------
void Actuation::fin_velocities(const Vector6 &nu, const Eigen::Matrix<double, 3, Eigen::Dynamic> *currents,
                               FinFlow &out) const {
  const long k = n_fins();
  out.velocity.resize(3, k);
  for (long i = 0; i < k; ++i)
    out.velocity.col(i) =
        currents == nullptr
            ? Vector3(nu.head<3>() + cross(nu.tail<3>(), fins_[i].position))  // still water: nothing subtracted
            : fins_[i].velocity_through_water(nu, currents->col(i));
}

void Actuation::fin_flow(double t, const In &q, const In &zeta, const Current *current, FinFlow &out) {
  const Vector6 nu = zeta.head<6>();
  if (current == nullptr || fins_.empty()) return fin_velocities(nu, nullptr, out);
  // the current at each fin's origin in the earth frame (once, at the vehicle's origin, for a uniform one),
  // turned into the body frame: R^T v_c
  const Matrix3 rotation = vehicle_rotation(q);
  const Vector3 origin = q.head<3>();
  const long k = n_fins();
  centres_.clear();
  if (current->uniform()) {
    centres_.push_back(origin);
  } else {
    for (const FinModel &fin : fins_) centres_.push_back(origin + rotation * fin.position);
  }
  current->rows(t, centres_, fin_rows_);
  fin_currents_.resize(3, k);
  for (long i = 0; i < k; ++i) {
    const Vector3 velocity = fin_rows_.velocity.row(current->uniform() ? 0 : i).transpose();
    fin_currents_.col(i) = rotation.transpose() * velocity;
  }
  fin_velocities(nu, &fin_currents_, out);
}

void Actuation::fin_effectiveness(const VectorX &angles, const FinFlow &flow, Matrix6x &out) const {
  out.resize(6, n_fins());
  for (long i = 0; i < n_fins(); ++i) out.col(i) = fins_[i].wrench_rate(angles[i], flow.velocity.col(i));
}

void Actuation::fin_allocation_ranges(const VectorX &angles, const FinFlow &flow, VectorX &lower,
                                      VectorX &upper) const {
  lower.resize(n_fins());
  upper.resize(n_fins());
  for (long i = 0; i < n_fins(); ++i)
    std::tie(lower[i], upper[i]) = fins_[i].allocation_range(angles[i], flow.velocity.col(i));
}

Vector6 Actuation::fin_wrench(const VectorX &angles, const FinFlow &flow) const {
  Vector6 sum = Vector6::Zero();  // fin_wrenches(...).sum(axis=1): fin by fin, in order
  for (long i = 0; i < n_fins(); ++i) sum += fins_[i].wrench(angles[i], flow.velocity.col(i));
  return sum;
}

}  // namespace uvms_native
