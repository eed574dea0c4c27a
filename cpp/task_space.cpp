// One concern: the task Jacobian J (12, nv) of paper eq. (4), [eta_dot; p_e_dot] = J zeta, as
// uvms_pin/terms.py's Terms.task_space builds it (not the paper's printed blocks: docs/paper_errata.md):
//   rows 0-2: R (the vehicle's rotation, body to earth) on the body's linear velocity;
//   rows 3-5: Fossen's T(Theta) (eq. 2.28) on its angular velocity, Theta the vehicle's ZYX angles;
//   rows 6-8: the end effector's velocity in the earth frame (its LOCAL_WORLD_ALIGNED frame Jacobian);
//   rows 9-11: the rates of its ZYX angles, T(Theta_e) R_e^T times its angular rows.
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/math.hpp"
#include "plant.hpp"

namespace uvms_native {

const RowMatrixX &Plant::task_jacobian(const In &q, int frame) {
  check_state(q, nullptr, nullptr);
  if (frame < 0 || frame >= static_cast<int>(model_.nframes)) throw InputError("frame", "names no frame");
  const auto id = static_cast<pinocchio::FrameIndex>(frame);
  // J does not depend on where the vehicle is: computed at the earth origin, for precision (plant.cpp, at_origin)
  pinocchio::computeJointJacobians(model_, data_, at_origin(q));
  const pinocchio::SE3 &end_effector = pinocchio::updateFramePlacement(model_, data_, id);
  frame_jacobian_.setZero();
  pinocchio::getFrameJacobian(model_, data_, id, pinocchio::LOCAL_WORLD_ALIGNED, frame_jacobian_);
  // the vehicle's rotation from q's quaternion (x y z w, as Eigen stores it), as pinocchio.XYZQUATToSE3 makes it
  const Matrix3 rotation = Eigen::Map<const Eigen::Quaterniond>(q.data() + 3).toRotationMatrix();
  const Matrix3 &end_rotation = end_effector.rotation();
  namespace rpy = pinocchio::rpy;
  const Matrix3 T = rpy::computeRpyJacobianInverse(rpy::matrixToRpy(rotation), pinocchio::LOCAL);
  const Matrix3 T_e = rpy::computeRpyJacobianInverse(rpy::matrixToRpy(end_rotation), pinocchio::LOCAL);
  RowMatrixX &J = task_jacobian_;
  J.setZero();
  J.block<3, 3>(0, 0) = rotation;
  J.block<3, 3>(3, 3) = T;
  J.middleRows<3>(6) = frame_jacobian_.topRows<3>();
  J.middleRows<3>(9).noalias() = (T_e * end_rotation.transpose()) * frame_jacobian_.bottomRows<3>();
  if (!J.allFinite()) throw InputError("result", "would not be finite");
  return J;
}

}  // namespace uvms_native
