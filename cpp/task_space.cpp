// One concern: the task Jacobian J (12, nv) of paper eq. (4), [eta_dot; p_e_dot] = J zeta, as
// uvms_pin/terms.py's Terms.task_space builds it (not the paper's printed blocks: docs/paper_errata.md):
//   rows 0-2: R (the vehicle's rotation, body to earth) on the body's linear velocity;
//   rows 3-5: Fossen's T(Theta) (eq. 2.28) on its angular velocity, Theta the vehicle's ZYX angles;
//   rows 6-8: the end effector's velocity in the earth frame (its LOCAL_WORLD_ALIGNED frame Jacobian);
//   rows 9-11: the rates of its ZYX angles, T(Theta_e) R_e^T times its angular rows.
// One function computes it, for the plant's getter (Plant::task_jacobian) and the closed loop's law and record.
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/math.hpp"
#include "plant.hpp"

namespace uvms_native {

Matrix3 vehicle_rotation(const In &q) { return Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix(); }

void task_space(const pinocchio::Model &model, pinocchio::Data &data, pinocchio::FrameIndex frame, const In &q,
                bool attitude, Matrix6x &frame_jacobian, TaskSpace &out) {
  // Terms.positions_and_jacobian: J's position blocks R and J_e,lin, eta[:3] = q[:3], p_e[:3]; with the
  // attitude, the Euler angles (Pinocchio's rpy) and their rows T(Theta) and T(Theta_e) R_e^T J_e,ang
  const pinocchio::SE3 &placement = pinocchio::updateFramePlacement(model, data, frame);
  frame_jacobian.setZero();
  pinocchio::getFrameJacobian(model, data, frame, pinocchio::LOCAL_WORLD_ALIGNED, frame_jacobian);
  const Matrix3 rotation = vehicle_rotation(q);
  out.J.setZero(12, model.nv);
  out.J.topLeftCorner<3, 3>() = rotation;
  out.J.middleRows<3>(6) = frame_jacobian.topRows<3>();
  out.eta.head<3>() = q.head<3>();
  // the passes run with the vehicle at the earth origin (plant.cpp, at_origin): moved back here
  out.p_e.head<3>() = placement.translation() + q.head<3>();
  out.eta.tail<3>().setZero();
  out.p_e.tail<3>().setZero();
  if (!attitude) return;
  namespace rpy = pinocchio::rpy;
  out.eta.tail<3>() = rpy::matrixToRpy(rotation);
  out.p_e.tail<3>() = rpy::matrixToRpy(placement.rotation());
  out.J.block<3, 3>(3, 3) = rpy::computeRpyJacobianInverse(Vector3(out.eta.tail<3>()), pinocchio::LOCAL);
  const Matrix3 rates =
      rpy::computeRpyJacobianInverse(Vector3(out.p_e.tail<3>()), pinocchio::LOCAL) * placement.rotation().transpose();
  out.J.bottomRows<3>().noalias() = rates * frame_jacobian.bottomRows<3>();
}

const RowMatrixX &Plant::task_jacobian(const In &q, int frame) {
  check_state(q, nullptr, nullptr);
  if (frame < 0 || frame >= static_cast<int>(model_.nframes)) throw InputError("frame", "names no frame");
  // J does not depend on where the vehicle is: computed at the earth origin, for precision (plant.cpp, at_origin)
  pinocchio::computeJointJacobians(model_, data_, at_origin(q));
  task_space(model_, data_, static_cast<pinocchio::FrameIndex>(frame), q, true, frame_jacobian_, task_);
  if (!task_.J.allFinite()) throw InputError("result", "would not be finite");
  return task_.J;
}

}  // namespace uvms_native
