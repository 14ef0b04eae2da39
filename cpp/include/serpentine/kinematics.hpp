#pragma once
// Forward and inverse kinematics of docs/design.md §3:
//   T_{j-1,j} = Rz(alpha_j) * Rx(theta_j) * Trans(0, L_j, 0),  frame 0 = base frame at a_0,
// with a_0 = (0, base, base_height) on the rail. Every function here is O(N), writes into
// caller-owned storage and allocates nothing.

#include <cmath>

#include "serpentine/detail/rotations.hpp"
#include "serpentine/manipulator.hpp"

namespace serpentine {

using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// The base joint a_0 for a base displacement along the rail.
inline Vec3 base_point(const Manipulator& m, double base) noexcept { return Vec3(0.0, base, m.base_height); }

/// Joint points a_0..a_N (rows of `joints`, N+1 x 3) for one configuration.
inline void forward_kinematics(const Manipulator& m, AnglesRef angles, double base,
                               Eigen::Ref<Points> joints) noexcept {
  Mat3 r = Mat3::Identity();
  Vec3 p = base_point(m, base);
  joints.row(0) = p.transpose();
  for (int j = 0; j < m.sections(); ++j) {
    r = r * detail::joint_rotation(angles(j, 0), angles(j, 1));
    p += m.lengths[j] * r.col(1);
    joints.row(j + 1) = p.transpose();
  }
}

/// Orientation of the distal (tip) frame R_N in the base frame.
inline Mat3 tip_rotation(const Manipulator& m, AnglesRef angles) noexcept {
  Mat3 r = Mat3::Identity();
  for (int j = 0; j < m.sections(); ++j) r = r * detail::joint_rotation(angles(j, 0), angles(j, 1));
  return r;
}

/// Frame R_j of every section j = 0..N, stacked as 3 x 3 blocks in a (3(N+1)) x 3 matrix.
inline void forward_frames(const Manipulator& m, AnglesRef angles,
                           Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 3>> frames) noexcept {
  Mat3 r = Mat3::Identity();
  frames.block<3, 3>(0, 0) = r;
  for (int j = 0; j < m.sections(); ++j) {
    r = r * detail::joint_rotation(angles(j, 0), angles(j, 1));
    frames.block<3, 3>(3 * (j + 1), 0) = r;
  }
}

/// How far the given joint points are from a valid arm: the largest |a_j - a_{j-1}| - L_j.
struct InverseResult {
  double max_length_error = 0.0;  ///< mm
  int worst_section = 0;          ///< 1-based section of that error (0 when there is none)
};

/// Per joint (cos alpha, sin alpha, cos theta, sin theta): the angles without the arctangents,
/// which the planner needs only when an arrangement is read (they cost a third of its step).
using JointCosines = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

namespace detail {

/// One joint of the analytic inverse: the cosines and sines of the joint whose section runs
/// along `chord`, given the parent frame `r`, which then becomes the section's frame.
inline Eigen::Vector4d inverse_joint(Mat3& r, const Vec3& chord) noexcept {
  // Normalised after the rotation: a frame built from cosines that are off by rounding would
  // otherwise feed its own scale error back into the next joint and grow without bound.
  const Vec3 d = (r.transpose() * chord).normalized();
  // cos(theta) >= 0 on the principal branch, so the rotation follows from d without trig.
  const double ct = std::sqrt(d.x() * d.x() + d.y() * d.y());  // |d| = 1: no overflow to guard
  const double st = d.z();
  const double ca = ct > 0 ? d.y() / ct : 1.0, sa = ct > 0 ? -d.x() / ct : 0.0;
  // r = r Rz(alpha) Rx(theta), column by column: Rz mixes columns 0 and 1, then Rx 1 and 2.
  const Vec3 c0 = ca * r.col(0) + sa * r.col(1), c1 = ca * r.col(1) - sa * r.col(0);
  r.col(0) = c0;
  r.col(1) = ct * c1 + st * r.col(2);
  r.col(2) = ct * r.col(2) - st * c1;
  return {ca, sa, ct, st};
}

inline void track_length_error(InverseResult& result, int section, double error) noexcept {
  if (error > result.max_length_error || !std::isfinite(error)) {
    result.max_length_error = error;
    result.worst_section = section;
  }
}

}  // namespace detail

/// The paper's analytic inverse: joint points (N+1 x 3) -> angles (N x 2).
/// The direction of each section is normalised, so the angles are those of the nearest arm;
/// the result says how far the points were from link lengths L_j. `tip_frame`, when given,
/// receives the distal frame R_N.
inline InverseResult joints_to_angles(const Manipulator& m, PointsRef joints, Eigen::Ref<Angles> angles,
                                      Mat3* tip_frame = nullptr) noexcept {
  InverseResult result;
  Mat3 r = Mat3::Identity();
  for (int j = 0; j < m.sections(); ++j) {
    const Vec3 chord = (joints.row(j + 1) - joints.row(j)).transpose();
    detail::track_length_error(result, j + 1, std::abs(chord.norm() - m.lengths[j]));
    const Eigen::Vector4d c = detail::inverse_joint(r, chord);
    angles(j, 0) = std::atan2(c[1], c[0]);
    angles(j, 1) = std::atan2(c[3], c[2]);
  }
  if (tip_frame) *tip_frame = r;
  return result;
}

/// The analytic inverse as cosines and sines (N x 4), and the distal frame R_N, for joint points
/// known to be an arm (the planner's): link lengths are not checked.
inline void joints_to_cosines(PointsRef joints, Eigen::Ref<JointCosines> cosines, Mat3& tip_frame) noexcept {
  tip_frame.setIdentity();
  for (Eigen::Index j = 0; j < cosines.rows(); ++j)
    cosines.row(j) =
        detail::inverse_joint(tip_frame, (joints.row(j + 1) - joints.row(j)).transpose()).transpose();
}

/// Angles (N x 2) of joint cosines and sines (N x 4).
inline void cosines_to_angles(const Eigen::Ref<const JointCosines>& cosines,
                              Eigen::Ref<Angles> angles) noexcept {
  for (Eigen::Index j = 0; j < cosines.rows(); ++j) {
    angles(j, 0) = std::atan2(cosines(j, 1), cosines(j, 0));
    angles(j, 1) = std::atan2(cosines(j, 3), cosines(j, 2));
  }
}

/// Tip Jacobian (6 x 2N): rows 0-2 the tip velocity, rows 3-5 the angular velocity of the
/// distal frame, both in the base frame; columns (alpha_1, theta_1, alpha_2, ...).
inline void tip_jacobian(const Manipulator& m, AnglesRef angles, Eigen::Ref<Jacobian> jac) noexcept {
  Mat3 r = Mat3::Identity();
  Vec3 tip = Vec3::Zero();  // relative to a_0: the base displacement does not matter
  for (int j = 0; j < m.sections(); ++j) {
    r = r * detail::joint_rotation(angles(j, 0), angles(j, 1));
    tip += m.lengths[j] * r.col(1);
  }
  r.setIdentity();
  Vec3 p = Vec3::Zero();
  for (int j = 0; j < m.sections(); ++j) {
    const Vec3 yaw_axis = r.col(2);  // Rz acts first, about z of the parent frame
    const Mat3 after_yaw = r * detail::rot_z(angles(j, 0));
    const Vec3 pitch_axis = after_yaw.col(0);
    jac.block<3, 1>(0, 2 * j) = yaw_axis.cross(tip - p);
    jac.block<3, 1>(3, 2 * j) = yaw_axis;
    jac.block<3, 1>(0, 2 * j + 1) = pitch_axis.cross(tip - p);
    jac.block<3, 1>(3, 2 * j + 1) = pitch_axis;
    r = after_yaw * detail::rot_x(angles(j, 1));
    p += m.lengths[j] * r.col(1);
  }
}

/// Total bend of one joint: the angle between the section and its parent, acos(cos a cos t).
inline double bend_angle(double alpha, double theta) noexcept {
  const Vec3 d = detail::joint_direction(alpha, theta);
  return std::atan2(std::hypot(d.x(), d.z()), d.y());
}

inline void bend_angles(AnglesRef angles, Eigen::Ref<Eigen::VectorXd> bends) noexcept {
  for (Eigen::Index j = 0; j < angles.rows(); ++j) bends[j] = bend_angle(angles(j, 0), angles(j, 1));
}

/// The first limit a configuration breaks; `joint == 0` when it breaks none.
struct LimitViolation {
  int joint = 0;  ///< 1-based
  Axis axis = Axis::yaw;
  double value = 0.0;  ///< rad
  double limit = 0.0;  ///< rad
  bool ok() const noexcept { return joint == 0; }
};

/// Limits are inclusive, with `slack` rad of tolerance for values computed by geometry.
inline LimitViolation check_limits(const Manipulator& m, AnglesRef angles, double slack = 1e-12) noexcept {
  for (int j = 0; j < m.sections(); ++j) {
    for (int a = 0; a < 2; ++a) {
      const double v = angles(j, a);
      if (!(std::abs(v) <= m.angle_limits(j, a) + slack))
        return {j + 1, static_cast<Axis>(a), v, m.angle_limits(j, a)};
    }
    if (std::isfinite(m.total_bend_limit)) {
      const double bend = bend_angle(angles(j, 0), angles(j, 1));
      if (!(bend <= m.total_bend_limit + slack)) return {j + 1, Axis::bend, bend, m.total_bend_limit};
    }
  }
  return {};
}

/// The joint limits as cosines, for checking JointCosines without arctangents: per joint
/// cos(yaw limit), cos(pitch limit), cos(total bend limit) (-1 when there is none), each
/// widened by `slack` rad.
inline void limit_cosines(const Manipulator& m,
                          Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> out,
                          double slack = 1e-12) noexcept {
  for (int j = 0; j < m.sections(); ++j) {
    out(j, 0) = std::cos(m.angle_limits(j, 0) + slack);
    out(j, 1) = std::cos(m.angle_limits(j, 1) + slack);
    out(j, 2) = std::isfinite(m.total_bend_limit) ? std::cos(std::min(m.total_bend_limit + slack, pi)) : -1.0;
  }
}

/// check_limits on cosines: |alpha| <= limit exactly when cos(alpha) >= cos(limit) (alpha in
/// (-pi, pi], limit < pi/2), likewise for theta, and cos(bend) = cos(alpha) cos(theta).
/// The arctangents are taken only to report a violation.
inline LimitViolation check_limits(
    const Manipulator& m,
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& cos_limits,
    const Eigen::Ref<const JointCosines>& c) noexcept {
  for (int j = 0; j < m.sections(); ++j) {
    if (!(c(j, 0) >= cos_limits(j, 0)))
      return {j + 1, Axis::yaw, std::atan2(c(j, 1), c(j, 0)), m.angle_limits(j, 0)};
    if (!(c(j, 2) >= cos_limits(j, 1)))
      return {j + 1, Axis::pitch, std::atan2(c(j, 3), c(j, 2)), m.angle_limits(j, 1)};
    if (!(c(j, 0) * c(j, 2) >= cos_limits(j, 2)))
      return {j + 1, Axis::bend, bend_angle(std::atan2(c(j, 1), c(j, 0)), std::atan2(c(j, 3), c(j, 2))),
              m.total_bend_limit};
  }
  return {};
}

}  // namespace serpentine
