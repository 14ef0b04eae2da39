#pragma once
// Part of the Controller (controller.hpp): bring-up sequencing: the drive's objects checked against its EDS,
// the SDO configuration in pre-operational, NMT start and the first TPDO, then the CiA 402 state machine
// towards operation enabled, one checked command at a time. docs/design.md §5, §9 (sequence steps 1 to 3).
// Member definitions only; include serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

inline void Controller::check_objects(int a, const DriveSetup& d, const PdoLayout& layout) const {
  if (!d.objects.known) return;
  const auto lacks = [&](std::uint16_t index, std::uint8_t sub, const char* what) {
    char text[64];
    std::snprintf(text, sizeof text, "0x%04X:%02X", index, sub);
    throw std::invalid_argument("node " + std::to_string(d.node) + " (axis " + std::to_string(a) +
                                "): " + d.objects.source + " has no " + text + " (" + what +
                                "), which serpentine needs to run a plan");
  };
  for (const std::uint16_t index : required_objects)
    if (!d.objects.find(index, 0)) lacks(index, 0, object_name(index));
  for (const std::uint16_t index : {layout.rpdo_communication(), layout.tpdo_communication()})
    for (const std::uint8_t sub : {1, 2})
      if (!d.objects.find(index, sub)) lacks(index, sub, pdo_object_name(index));
  for (const std::uint16_t index : {layout.rpdo_mapping(), layout.tpdo_mapping()})
    for (const std::uint8_t sub : {0, 1, 2})
      if (!d.objects.find(index, sub)) lacks(index, sub, pdo_object_name(index));
}

// The bring-up by SDO, per drive (docs/design.md §9; the README lists it object by object). In
// profile position every drive's whole list is queued at once; continuous motion first asks every
// drive what it is (0x6502 among it), because the mode of the run depends on all of their answers
// (decide_motion), and only then configures them.
inline void Controller::begin_configuring(std::int64_t now_ns) noexcept {
  mode_decided_ = config_.motion == MotionMode::profile_position;
  for (int a = 0; a < axes_count_; ++a) {
    add_identity_jobs(a);
    if (mode_decided_) add_configuration_jobs(a);
  }
  set_phase(ControllerPhase::configuring, now_ns);
}

inline void Controller::add_identity_jobs(int a) noexcept {
  const AxisState& x = axes_[a];
  add_job(a, object::device_type, 0, 0, 4, JobCheck::device_type, true);
  if (!(x.setup && x.setup->objects.known))  // no EDS: the required objects must answer
    for (const std::uint16_t index : required_objects)
      if (index != object::device_type) add_job(a, index, 0, 0, 4, JobCheck::probe, true);
  add_optional(a, object::supported_drive_modes, 0, 0, 4, JobCheck::supported_modes, true);
  add_optional(a, object::error_register, 0, 0, 1, JobCheck::error_register, true);
  add_optional(a, object::error_code, 0, 0, 2, JobCheck::error_code, true);
}

inline void Controller::add_configuration_jobs(int a) noexcept {
  const DriveLimits& limits = table_.limits;
  AxisState& x = axes_[a];
  const auto u32 = [](std::int64_t v) { return static_cast<std::uint32_t>(v); };
  add_pdo(a, rpdo_sequence(x.layout, x.node));
  add_pdo(a, tpdo_sequence(x.layout, x.node));
  if (x.layout.disable_other_tpdos)
    for (int n = 1; n <= 4; ++n)
      if (n != x.layout.tpdo)
        add_optional(a, static_cast<std::uint16_t>(pdo::tpdo_communication + n - 1), 1,
                     cob::tpdo(n, x.node) | pdo::not_valid, 4);
  add_job(a, object::modes_of_operation, 0, run_mode(), 1);
  add_job(a, object::modes_of_operation_display, 0, 0, 1, JobCheck::mode_display, true);
  if (continuous_) {  // the interpolation period is the SYNC period (validated: whole ms)
    add_optional(a, object::interpolation_time_period, 1, u32(config_.sync_period_ns / 1'000'000), 1);
    add_optional(a, object::interpolation_time_period, 2, static_cast<std::uint8_t>(-3), 1);
    add_optional(a, object::following_error_window, 0, u32(config_.following_error_window), 4);
  }
  add_optional(a, object::software_position_limit, 1, u32(limits.min_position[a]), 4);
  add_optional(a, object::software_position_limit, 2, u32(limits.max_position[a]), 4);
  add_optional(a, object::max_profile_velocity, 0, u32(limits.max_velocity[a]), 4);
  if (!continuous_) {  // CSP has no profile; 0x6084 is only its halt ramp, written once
    add_job(a, object::profile_velocity, 0, u32(limits.max_velocity[a]), 4, JobCheck::velocity);
    add_job(a, object::profile_acceleration, 0, u32(limits.max_acceleration[a]), 4, JobCheck::acceleration);
  }
  x.has_deceleration = add_optional(a, object::profile_deceleration, 0, u32(limits.max_acceleration[a]), 4,
                                    JobCheck::deceleration);
  add_optional(a, object::quick_stop_option_code, 0, config_.quick_stop_option, 2);
  const double quick =
      static_cast<double>(limits.max_acceleration[a]) * config_.quick_stop_deceleration_factor;
  add_optional(a, object::quick_stop_deceleration, 0,
               u32(std::min<double>(quick, std::numeric_limits<std::uint32_t>::max())), 4);
  add_optional(a, object::abort_connection_option_code, 0,
               static_cast<std::uint16_t>(config_.abort_connection_option), 2);
  add_optional(a, object::position_window, 0, u32(config_.target_window), 4);
  x.consumer_count = x.consumer_sub = x.consumer_free = 0;
  if (!add_optional(a, object::consumer_heartbeat_time, 0, 0, 1, JobCheck::consumer_count, true))
    finish_heartbeat_jobs(a);
}

// Continuous asked for and every drive has said what it is: CSP if all of them have it (0x6502
// bit 7), else the whole run in profile position, each drive without it named (drives cannot mix
// modes in one synchronised motion). Online waypoints need CSP: without it the bring-up fails.
inline void Controller::decide_motion(std::int64_t now_ns) noexcept {
  continuous_ = true;
  for (const AxisState& x : axes_)
    if (!(x.modes_read && (x.modes & operation_mode::csp_supported_bit))) continuous_ = false;
  if (!continuous_)
    for (int a = 0; a < axes_count_; ++a) {
      const AxisState& x = axes_[a];
      if (x.modes_read && (x.modes & operation_mode::csp_supported_bit)) continue;
      DriveNote n = axis_note(NoteKind::no_csp, a, object::supported_drive_modes, 0);
      n.value = x.modes;
      n.code = x.modes_read ? 0 : 1;
      emit_note(n);
      if (config_.online) {
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = "online waypoints need cyclic synchronous position (0x6502 bit 7) on every drive";
        f.index = object::supported_drive_modes;
        f.code = x.modes;
        f.extra = operation_mode::csp_supported_bit;
        fail(f, now_ns);
        return;
      }
    }
  for (int a = 0; a < axes_count_; ++a) {
    const AxisState& x = axes_[a];
    if (!continuous_ && x.modes_read && !(x.modes & 1u)) {
      Fault f = axis_fault(FaultClass::bring_up, a);
      f.detail = "the drive does not support profile position mode (0x6502 bit 0)";
      f.index = object::supported_drive_modes;
      f.code = x.modes;
      f.extra = 1;
      fail(f, now_ns);
      return;
    }
  }
  mode_decided_ = true;
  for (int a = 0; a < axes_count_; ++a) add_configuration_jobs(a);
}

inline void Controller::begin_starting(std::int64_t now_ns) noexcept {
  for (AxisState& x : axes_) x.job_count = x.job_next = 0;
  enqueue(nmt_frame(NmtCommand::start, 0));
  sync_running_ = true;
  next_sync_ns_ = now_ns;
  start_sync_ = syncs_enqueued_;
  phase_deadline_ns_ = now_ns + config_.state_timeout_ns;
  set_phase(ControllerPhase::starting, now_ns);
}

inline void Controller::tick_starting(std::int64_t now_ns) noexcept {
  bool all = true;
  for (int a = 0; a < axes_count_; ++a) {
    const AxisState& x = axes_[a];
    if (!(x.have_tpdo && x.tpdo_sync > start_sync_)) {
      all = false;
      if (now_ns > phase_deadline_ns_) {
        Fault f = axis_fault(FaultClass::pdo_timeout, a);
        f.elapsed_ns = config_.state_timeout_ns;
        f.detail = "none since NMT start";
        fail(f, now_ns);
        return;
      }
    }
  }
  if (!all) return;
  for (AxisState& x : axes_) {
    x.target = x.position;
    x.command_sync = start_sync_;
  }
  set_phase(ControllerPhase::enabling, now_ns);
}

inline DriveState Controller::state_after(DriveState state, std::uint16_t word) noexcept {
  if (state == DriveState::fault)
    return word == controlword::fault_reset ? DriveState::switch_on_disabled : DriveState::fault;
  return next_state(next_state(state, decode_controlword(word)), decode_controlword(word));
}

inline Fault Controller::enabling_fault(int a, const char* why, std::int64_t now_ns) const noexcept {
  Fault f = axis_fault(FaultClass::bring_up, a);
  f.index = object::statusword;
  f.code = axes_[a].statusword;
  f.detail = why;
  f.elapsed_ns = now_ns - start_ns_;
  return f;
}

// The whole bring-up took too long (a drive that keeps changing state, or a slow bus).
inline void Controller::bring_up_overdue(std::int64_t now_ns) noexcept {
  int a = 0;
  while (a + 1 < axes_count_ && axes_[a].enabled) ++a;
  if (phase_ == ControllerPhase::configuring)
    for (int b = 0; b < axes_count_; ++b)
      if (axes_[b].job_next < axes_[b].job_count || axes_[b].job_issued) {
        a = b;
        break;
      }
  fail(enabling_fault(a, "not operation enabled within the bring-up deadline", now_ns), now_ns);
}

inline void Controller::tick_enabling(std::int64_t now_ns) noexcept {
  bool all = true;
  for (int a = 0; a < axes_count_ && !fault_; ++a) {
    AxisState& x = axes_[a];
    if (x.enabled) continue;
    all = false;
    const bool seen = evidence(x);
    const DriveState state = decode_statusword(x.statusword);
    const bool faulted = state == DriveState::fault || state == DriveState::fault_reaction_active;
    if (x.awaiting) {
      if (seen && state == x.expected) {
        x.awaiting = false;
      } else if (seen && faulted && x.fault_resets > 0 && x.controlword != controlword::fault_reset) {
        // Cleared by its one reset, then faulted again (e.g. whenever its power stage is on).
        fail(enabling_fault(a, "faulted again after its one fault reset", now_ns), now_ns);
        return;
      } else if (seen && faulted && x.fault_resets == 0 && x.expected != DriveState::fault) {
        x.awaiting = false;  // a fault on the way: it gets its one reset below
      } else {
        if (now_ns > x.deadline_ns) {
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.index = object::controlword;
          f.code = x.statusword;
          f.extra = static_cast<std::uint32_t>(x.expected);
          f.value = x.controlword;
          f.elapsed_ns = config_.state_timeout_ns;
          if (faulted && x.controlword == controlword::fault_reset)
            f.detail = "the fault persists after its fault reset";
          fail(f, now_ns);
        }
        continue;
      }
    } else if (!seen && x.commanded) {
      continue;
    }
    if (state == DriveState::operation_enabled && x.commanded) {
      x.enabled = true;
      continue;
    }
    if (faulted && x.fault_resets > 0) {  // never a second reset in one bring-up
      fail(enabling_fault(a, "faulted again after its one fault reset", now_ns), now_ns);
      return;
    }
    std::uint16_t word;
    if (state == DriveState::operation_enabled) {
      word = controlword::disable_operation;  // found enabled: re-enable, dropping old moves
    } else {
      const std::optional<std::uint16_t> next = controlword_towards_operation_enabled(state, x.controlword);
      if (!next) {  // a state the drive leaves by itself: wait, within the deadline
        x.commanded = true;
        x.awaiting = true;
        x.expected =
            state == DriveState::fault_reaction_active ? DriveState::fault : DriveState::switch_on_disabled;
        x.deadline_ns = now_ns + config_.state_timeout_ns;
        continue;
      }
      word = *next;
    }
    if (word == controlword::fault_reset) ++x.fault_resets;
    x.expected = state_after(state, word);
    x.awaiting = true;
    x.commanded = true;
    x.deadline_ns = now_ns + config_.state_timeout_ns;
    command(a, word, x.target);
  }
  if (fault_ || !all) return;
  for (AxisState& x : axes_)
    if (!x.enabled) return;
  enabled_ns_ = now_ns;
  begin_step(0, now_ns);
}

}  // namespace serpentine::canopen
