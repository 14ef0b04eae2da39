#pragma once
// Part of the DriveSimulator (drive_simulator.hpp): cyclic synchronous position (0x6060 = 8).
// Every new target is reached linearly over one interpolation period (0x60C2) from where the
// demand is, no faster than 0x607F; what is left of the previous set-point when the next one
// arrives is the following error. Member definitions only; include
// serpentine/canopen/drive_simulator.hpp.

#include "serpentine/canopen/drive_simulator.hpp"

namespace serpentine::canopen {

// The demand now: the CSP interpolation while it drives the axis, else the profile's.
inline MotionSample DriveSimulator::current_motion(std::int64_t now_ns) const noexcept {
  if (!in_csp() || halted_) return profile_.at(now_ns);
  MotionSample sample;
  if (now_ns >= csp_end_ns_ || csp_end_ns_ <= csp_start_ns_) {
    sample.position = csp_to_;
    sample.velocity = 0.0;
    sample.done = true;
    return sample;
  }
  const double span = static_cast<double>(csp_end_ns_ - csp_start_ns_);
  const double f = static_cast<double>(now_ns - csp_start_ns_) / span;
  sample.position = csp_from_ + (csp_to_ - csp_from_) * f;
  sample.velocity = (csp_to_ - csp_from_) / span * 1e9;
  sample.done = false;
  return sample;
}

inline void DriveSimulator::csp_hold(std::int64_t now_ns, double position) noexcept {
  csp_from_ = csp_to_ = position;
  csp_start_ns_ = csp_end_ns_ = now_ns;
  csp_lag_ = 0.0;
}

// Halt (controlword bit 8) in CSP: from the interpolation's position and velocity down with
// 0x6084, and set-points are ignored while it is set; released, CSP resumes from rest there.
inline void DriveSimulator::apply_csp_halt(std::uint16_t word, std::int64_t now_ns) noexcept {
  const bool halt = word & controlword::halt;
  if (halt && !halted_) {
    const MotionSample here = current_motion(now_ns);
    profile_.plan_stop(now_ns, here.position, here.velocity, profile_deceleration_);
    halted_ = true;
  } else if (!halt && halted_) {
    const double here = profile_.at(now_ns).position;
    halted_ = false;
    csp_hold(now_ns, here);
    profile_.hold(here);
  }
  update_motion(now_ns);
}

// 0x607A was written in CSP: interpolate to it over one period from the demand now (not while
// halted: the set-point is ignored).
inline void DriveSimulator::csp_command(std::int64_t now_ns) noexcept {
  if (halted_) return;
  const MotionSample here = current_motion(now_ns);
  csp_lag_ = std::abs(csp_to_ - here.position);  // the previous set-point's unreached part
  std::int64_t target = target_position_;
  internal_limit_ = target < min_position_limit_ || target > max_position_limit_;
  target = std::clamp<std::int64_t>(target, min_position_limit_, max_position_limit_);
  double period_ns = static_cast<double>(interpolation_value_) * 1e9;
  for (int k = 0; k > interpolation_index_; --k) period_ns /= 10.0;
  const double distance = std::abs(static_cast<double>(target) - here.position);
  const double fastest_ns =
      max_profile_velocity_ > 0 ? distance / static_cast<double>(max_profile_velocity_) * 1e9 : 0.0;
  csp_from_ = here.position;
  csp_to_ = static_cast<double>(target);
  csp_start_ns_ = now_ns;
  csp_end_ns_ = now_ns + static_cast<std::int64_t>(std::ceil(std::max(period_ns, fastest_ns)));
  active_target_ = static_cast<std::int32_t>(target);
  update_motion(now_ns);
  update_following_error(now_ns);
}

}  // namespace serpentine::canopen
