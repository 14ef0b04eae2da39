#pragma once
// The coupled cable model of docs/design.md §4. A cable at angle phi passes each joint between two
// disc faces, at (r cos phi, -h, r sin phi) on the proximal side and (r cos phi, +h, r sin phi)
// on the distal side, so across one joint its length is |R(alpha, theta) p_d - p_p|.
// Cable i of section k crosses the gaps of joints 1..k: its length change is the sum over them.

#include <Eigen/Cholesky>
#include <cmath>

#include "serpentine/detail/rotations.hpp"
#include "serpentine/manipulator.hpp"

namespace serpentine {

/// Length of a cable across one joint, mm (2h when straight).
inline double gap_length(const Manipulator& m, double alpha, double theta, double phi) noexcept {
  const Vec3 distal(m.cable_radius * std::cos(phi), m.disc_offset, m.cable_radius * std::sin(phi));
  const Vec3 proximal(distal.x(), -m.disc_offset, distal.z());
  return (detail::joint_rotation(alpha, theta) * distal - proximal).norm();
}

/// Gap length and its derivatives with respect to alpha and theta.
inline Eigen::Vector3d gap_length_and_gradient(const Manipulator& m, double alpha, double theta,
                                               double phi) noexcept {
  const Vec3 distal(m.cable_radius * std::cos(phi), m.disc_offset, m.cable_radius * std::sin(phi));
  const Vec3 proximal(distal.x(), -m.disc_offset, distal.z());
  const Vec3 v = detail::joint_rotation(alpha, theta) * distal - proximal;
  const double length = v.norm();
  const double ca = std::cos(alpha), sa = std::sin(alpha), ct = std::cos(theta), st = std::sin(theta);
  Mat3 d_rz, d_rx;
  d_rz << -sa, -ca, 0, ca, -sa, 0, 0, 0, 0;
  d_rx << 0, 0, 0, 0, -st, -ct, 0, ct, -st;
  const Vec3 dv_dalpha = d_rz * detail::rot_x(theta) * distal;
  const Vec3 dv_dtheta = detail::rot_z(alpha) * d_rx * distal;
  return {length, v.dot(dv_dalpha) / length, v.dot(dv_dtheta) / length};
}

/// Change of every cable length (N x 3, mm; row k-1 = section k) for a configuration.
/// Cost O(N^2): each cable sums over every joint it crosses.
inline void cable_displacements(const Manipulator& m, AnglesRef angles, Eigen::Ref<CableMatrix> dl) noexcept {
  const double straight = 2.0 * m.disc_offset;
  for (int k = 1; k <= m.sections(); ++k)
    for (int i = 0; i < cables_per_section; ++i) {
      const double phi = m.cable_angle(k, i);
      double sum = 0.0;
      for (int j = 0; j < k; ++j) sum += gap_length(m, angles(j, 0), angles(j, 1), phi) - straight;
      dl(k - 1, i) = sum;
    }
}

/// d(cable displacement)/d(angles): 3N x 2N, row 3(k-1)+i, column 2(j-1)+axis; zero for j > k.
inline void cable_jacobian(const Manipulator& m, AnglesRef angles, Eigen::Ref<Eigen::MatrixXd> jac) noexcept {
  jac.setZero();
  for (int k = 1; k <= m.sections(); ++k)
    for (int i = 0; i < cables_per_section; ++i) {
      const double phi = m.cable_angle(k, i);
      const int row = cables_per_section * (k - 1) + i;
      for (int j = 0; j < k; ++j) {
        const Eigen::Vector3d g = gap_length_and_gradient(m, angles(j, 0), angles(j, 1), phi);
        jac(row, 2 * j) = g[1];
        jac(row, 2 * j + 1) = g[2];
      }
    }
}

/// Outcome of the cable inverse. On failure `angles` holds the best estimate found, and
/// `section` names where the cable lengths could not be matched.
struct CableInverseResult {
  bool converged = false;
  int section = 0;        ///< 1-based section that failed (0 on success)
  double residual = 0.0;  ///< largest |model - given| cable displacement, mm
  int iterations = 0;     ///< Gauss-Newton iterations, all sections together
};

/// Cable displacements (N x 3) -> angles (N x 2). Solved section by section, proximal first:
/// section k's three cables fix joint k once joints 1..k-1 are known (Gauss-Newton on a 3 x 2
/// system from the straight pose). Succeeds only when every cable matches to `tolerance`,
/// relative to the size of its section's displacements (so tolerance * (1 + max |dl_k|) mm: the
/// sums over up to N gaps carry rounding in proportion); inconsistent lengths (three cables that
/// no joint angle explains) are reported, not guessed.
inline CableInverseResult cable_angles(const Manipulator& m, CableRef dl, Eigen::Ref<Angles> angles,
                                       double tolerance = 1e-12, int max_iterations = 100) noexcept {
  CableInverseResult result;
  const double straight = 2.0 * m.disc_offset;
  angles.setZero();
  for (int k = 1; k <= m.sections(); ++k) {
    // What joints 1..k-1 already contribute to section k's cables.
    Eigen::Vector3d target;
    for (int i = 0; i < cables_per_section; ++i) {
      const double phi = m.cable_angle(k, i);
      double sum = 0.0;
      for (int j = 0; j + 1 < k; ++j) sum += gap_length(m, angles(j, 0), angles(j, 1), phi) - straight;
      target[i] = dl(k - 1, i) - sum;
    }
    const auto residual_of = [&](const Eigen::Vector2d& q, Eigen::Vector3d& res,
                                 Eigen::Matrix<double, 3, 2>* jac) {
      for (int i = 0; i < cables_per_section; ++i) {
        const Eigen::Vector3d g = gap_length_and_gradient(m, q[0], q[1], m.cable_angle(k, i));
        res[i] = g[0] - straight - target[i];
        if (jac) (*jac)(i, 0) = g[1], (*jac)(i, 1) = g[2];
      }
    };
    Eigen::Vector2d q = Eigen::Vector2d::Zero();
    Eigen::Vector3d res;
    Eigen::Matrix<double, 3, 2> jac;
    residual_of(q, res, &jac);
    for (int it = 0; it < max_iterations; ++it) {
      ++result.iterations;
      const Eigen::Vector2d step = (jac.transpose() * jac).ldlt().solve(-jac.transpose() * res);
      // Backtrack so that the residual never grows: keeps the solve inside the smooth region.
      double scale = 1.0;
      Eigen::Vector3d trial_res;
      Eigen::Vector2d trial;
      for (int halvings = 0; halvings < 30; ++halvings, scale *= 0.5) {
        trial = q + scale * step;
        residual_of(trial, trial_res, nullptr);
        if (trial_res.norm() <= res.norm()) break;
      }
      const bool stalled = (trial - q).norm() < 1e-15;
      q = trial;
      residual_of(q, res, &jac);
      if (stalled || res.cwiseAbs().maxCoeff() < 1e-3 * tolerance * (1.0 + target.cwiseAbs().maxCoeff()))
        break;
    }
    angles(k - 1, 0) = q[0];
    angles(k - 1, 1) = q[1];
    const double worst = res.cwiseAbs().maxCoeff();
    if (!(worst <= result.residual)) result.residual = worst;
    const double allowed = tolerance * (1.0 + dl.row(k - 1).cwiseAbs().maxCoeff());
    if (!(worst <= allowed) && result.section == 0) result.section = k;
  }
  result.converged = result.section == 0;
  return result;
}

}  // namespace serpentine
