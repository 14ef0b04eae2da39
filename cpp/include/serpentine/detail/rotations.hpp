#pragma once
// Elementary rotations of docs/design.md §3: Rz for yaw (alpha), Rx for pitch (theta).

#include <algorithm>
#include <cmath>

#include "serpentine/types.hpp"

namespace serpentine::detail {

inline Mat3 rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

inline Mat3 rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

/// Rz(alpha) * Rx(theta) from the cosines and sines of both angles.
inline Mat3 joint_rotation(double ca, double sa, double ct, double st) {
  Mat3 r;
  r << ca, -sa * ct, sa * st,  //
      sa, ca * ct, -ca * st,   //
      0, st, ct;
  return r;
}

/// The rotation of one universal joint: Rz(alpha) * Rx(theta).
inline Mat3 joint_rotation(double alpha, double theta) {
  return joint_rotation(std::cos(alpha), std::sin(alpha), std::cos(theta), std::sin(theta));
}

/// Unit direction of a section in its parent frame: R(alpha, theta) * e_y.
inline Vec3 joint_direction(double alpha, double theta) {
  return Vec3(-std::cos(theta) * std::sin(alpha), std::cos(theta) * std::cos(alpha), std::sin(theta));
}

/// Rotation vector (axis * angle) of a rotation matrix; used to compare orientations.
inline Vec3 rotation_log(const Mat3& r) {
  const double cos_angle = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  const double angle = std::acos(cos_angle);
  const Vec3 w(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  if (angle < 1e-8) return 0.5 * w;
  return angle / (2.0 * std::sin(angle)) * w;
}

}  // namespace serpentine::detail
