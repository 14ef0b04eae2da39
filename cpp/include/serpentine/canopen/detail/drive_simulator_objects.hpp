#pragma once
// Part of the DriveSimulator (drive_simulator.hpp): the object dictionary over the bus: the SDO server
// (expedited only, with the aborts a strict drive gives), the RPDOs it takes and the TPDOs it sends on SYNC
// or on change, as the PDO objects written by SDO say (drive_pdos.hpp). docs/design.md §10.2, §5. Member
// definitions only; include serpentine/canopen/drive_simulator.hpp.

#include "serpentine/canopen/drive_simulator.hpp"

namespace serpentine::canopen {

inline void DriveSimulator::handle_sync(std::int64_t now_ns) noexcept {
  ++counters_.syncs;
  if (nmt_ != NmtState::operational) return;
  for (PdoChannel& c : pdos_.tpdos()) {
    if (!c.valid() || c.transmission < 1 || c.transmission > 240) continue;
    if (++c.syncs < c.transmission) continue;
    c.syncs = 0;
    respond(tpdo_frame(c), now_ns);
  }
}

// TPDOs of type 254 / 255: sent when their data change (no event timer, no inhibit time).
inline void DriveSimulator::send_changed_tpdos(std::int64_t now_ns) noexcept {
  if (nmt_ != NmtState::operational) return;
  for (PdoChannel& c : pdos_.tpdos()) {
    if (!c.valid() || c.transmission < 254) continue;
    const CanFrame frame = tpdo_frame(c);
    if (c.sent && frame == c.last) continue;
    c.sent = true;
    c.last = frame;
    respond(frame, now_ns);
  }
}

inline CanFrame DriveSimulator::tpdo_frame(const PdoChannel& c) const noexcept {
  CanFrame frame{c.can_id(), 0, {}};
  std::size_t at = 0;
  for (std::size_t k = 0; k < c.count; ++k) {
    const std::uint32_t e = c.entries[k];
    const std::size_t bytes = (e & 0xFF) / 8;
    put_le(&frame.data[at],
           read_object(static_cast<std::uint16_t>(e >> 16), static_cast<std::uint8_t>(e >> 8)), bytes);
    at += bytes;
  }
  frame.dlc = static_cast<std::uint8_t>(at);
  return frame;
}

inline void DriveSimulator::handle_rpdo(const CanFrame& frame, std::int64_t now_ns) noexcept {
  ++counters_.rpdos;
  const PdoChannel* c = pdos_.rpdo_for(frame.id);
  if (!c) return;
  if (frame.dlc < c->bytes()) {
    // Shorter than its mapping: not processed (CiA 301), a momentary event, not latched.
    if (nmt_ != NmtState::stopped) {
      ++counters_.emcys;
      respond(emcy_frame(config_.node_id, emcy_code::pdo_length_error,
                         error_register_ | error_register_bits(emcy_code::pdo_length_error)),
              now_ns);
    }
    return;
  }
  // Everything but the controlword first, so that a new set-point sees its target (cia402.hpp).
  std::size_t at = 0;
  bool have_controlword = false, have_target = false;
  std::uint16_t word = 0;
  for (std::size_t k = 0; k < c->count; ++k) {
    const std::uint32_t e = c->entries[k];
    const std::size_t bytes = (e & 0xFF) / 8;
    const std::uint32_t value = get_le(&frame.data[at], bytes);
    at += bytes;
    const auto index = static_cast<std::uint16_t>(e >> 16);
    if (index == object::controlword) {
      have_controlword = true;
      word = static_cast<std::uint16_t>(value);
    } else if (index == object::target_position) {
      target_position_ = static_cast<std::int32_t>(value);
      have_target = true;
    } else {
      write_object(index, 0, value, 0, now_ns);  // refused values are dropped, as by a drive
    }
  }
  if (have_controlword) apply_controlword(word, now_ns);
  if (have_target && in_csp()) csp_command(now_ns);
}

inline void DriveSimulator::handle_sdo(const CanFrame& frame, std::int64_t now_ns) noexcept {
  if (frame.dlc != 8) {
    ++counters_.malformed_frames;
    return;
  }
  ++counters_.sdo_requests;
  const SdoRequest request = decode_sdo_request(frame);
  const auto abort = [&](std::uint32_t code) {
    ++counters_.sdo_aborts;
    respond(sdo_abort_frame(cob::sdo_tx(config_.node_id), request.index, request.sub, code), now_ns);
  };
  switch (request.kind) {
    case SdoRequest::Kind::abort:
      return;  // expedited transfers hold no state to drop
    case SdoRequest::Kind::unsupported:
      abort(sdo_abort::command_specifier);
      return;
    case SdoRequest::Kind::download:
    case SdoRequest::Kind::upload:
      break;
  }
  if (abort_next_sdo_) {
    abort_next_sdo_ = false;
    abort(injected_abort_code_);
    return;
  }
  if (request.kind == SdoRequest::Kind::download) {
    const std::uint32_t code = write_object(request.index, request.sub, request.value, request.size, now_ns);
    if (code != 0)
      abort(code);
    else
      respond(sdo_download_response(config_.node_id, request.index, request.sub), now_ns);
  } else {
    std::uint32_t code = 0;
    const detail::ObjectEntry* entry = lookup(request.index, request.sub, code);
    if (!entry)
      abort(code);
    else
      respond(sdo_upload_response(config_.node_id, request.index, request.sub,
                                  read_object(request.index, request.sub), entry->size),
              now_ns);
  }
}

// The table entry, or null with the abort code; 0x1016 has `consumer_entries` sub-indices.
inline const detail::ObjectEntry* DriveSimulator::lookup(std::uint16_t index, std::uint8_t sub,
                                                         std::uint32_t& code) const noexcept {
  for (const std::uint16_t absent : config_.absent_objects)
    if (absent != 0 && absent == index) {
      code = sdo_abort::no_object;
      return nullptr;
    }
  if (index == object::consumer_heartbeat_time && sub > consumer_count()) {
    code = sdo_abort::no_sub_index;
    return nullptr;
  }
  return detail::find_drive_object(index, sub, code);
}

inline std::uint32_t DriveSimulator::read_object(std::uint16_t index, std::uint8_t sub) const noexcept {
  if (DrivePdoSet::owns(index)) return pdos_.read(index, sub);
  switch (index) {
    case 0x1000:
      return config_.device_type;
    case 0x1001:
      return error_register_;
    case 0x1016:
      return sub == 0 ? static_cast<std::uint32_t>(consumer_count()) : consumers_[sub - 1].entry;
    case 0x1017:
      return heartbeat_ms_;
    case 0x1018:
      if (sub == 0) return 4;
      return sub == 4 && config_.identity[3] == 0 ? config_.node_id : config_.identity[sub - 1];
    case 0x603F:
      return error_code_;
    case 0x6040:
      return controlword_;
    case 0x6007:
      return static_cast<std::uint16_t>(abort_connection_option_);
    case 0x605A:
      return static_cast<std::uint16_t>(quick_stop_option_);
    case 0x6085:
      return quick_stop_deceleration_;
    case 0x6502:
      return config_.supported_modes;
    case 0x60C2:
      return sub == 0   ? 2u
             : sub == 1 ? interpolation_value_
                        : static_cast<std::uint8_t>(interpolation_index_);
    case 0x6041:
      return statusword();
    case 0x6060:
      return static_cast<std::uint8_t>(mode_);
    case 0x6061:
      return static_cast<std::uint8_t>(mode_of_operation_display());
    case 0x6064:
      return static_cast<std::uint32_t>(position_actual());
    case 0x6065:
      return following_error_window_;
    case 0x6067:
      return position_window_;
    case 0x607A:
      return static_cast<std::uint32_t>(target_position_);
    case 0x607D:
      return sub == 0   ? 2u
             : sub == 1 ? static_cast<std::uint32_t>(min_position_limit_)
                        : static_cast<std::uint32_t>(max_position_limit_);
    case 0x607F:
      return max_profile_velocity_;
    case 0x6081:
      return profile_velocity_;
    case 0x6083:
      return profile_acceleration_;
    case 0x6084:
      return profile_deceleration_;
    default:
      return 0;
  }
}

// 0 on success, else the abort code. `size` 0 means the client did not indicate it.
inline std::uint32_t DriveSimulator::write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t raw,
                                                  std::uint8_t size, std::int64_t now_ns) noexcept {
  std::uint32_t code = 0;
  const detail::ObjectEntry* entry = lookup(index, sub, code);
  if (!entry) return code;
  if (entry->access == detail::Access::read_only) return sdo_abort::read_only;
  if (size != 0 && size != entry->size) return sdo_abort::length_mismatch;
  if (entry->size < 4) raw &= (1u << (8 * entry->size)) - 1;
  const std::int32_t value = sign_extend(raw, entry->size);
  if (DrivePdoSet::owns(index)) return pdos_.write(index, sub, raw);
  switch (index) {
    case 0x1016: {
      if (raw >> 24) return sdo_abort::value_range;  // bits 31..24 are reserved
      // CiA 301: two entries must not watch the same node.
      const std::uint32_t node = (raw >> 16) & 0xFF;
      for (std::size_t k = 0; k < consumer_count(); ++k)
        if (k != sub - 1u && node != 0 && (raw & 0xFFFF) != 0 && consumer_configured(k) &&
            consumer_node(k) == node)
          return sdo_abort::parameter_incompatibility;
      Consumer& c = consumers_[sub - 1];
      c.entry = raw;
      c.seen = false;  // monitoring restarts with the next heartbeat
      c.timed_out = false;
      return 0;
    }
    case 0x605A:
      // Only these two are simulated: ramp down (0x6084 or 0x6085), then switch on disabled.
      if (value != 1 && value != 2) return sdo_abort::value_range;
      quick_stop_option_ = static_cast<std::int16_t>(value);
      return 0;
    case 0x6007:
      // 0 no action, 1 fault, 2 disable voltage, 3 quick stop; manufacturer codes (< 0) are not simulated.
      if (value < 0 || value > 3) return sdo_abort::value_range;
      abort_connection_option_ = static_cast<std::int16_t>(value);
      return 0;
    case 0x6085:
      if (raw == 0) return sdo_abort::value_too_low;
      quick_stop_deceleration_ = raw;
      return 0;
    case 0x1017:
      heartbeat_ms_ = static_cast<std::uint16_t>(raw);
      next_heartbeat_ns_ = now_ns + heartbeat_ms_ * 1'000'000ll;
      return 0;
    case 0x6040:
      apply_controlword(static_cast<std::uint16_t>(raw), now_ns);
      return 0;
    case 0x6060:
      if (value != operation_mode::none && value != operation_mode::profile_position &&
          !(value == operation_mode::cyclic_synchronous_position &&
            (config_.supported_modes & operation_mode::csp_supported_bit)))
        return sdo_abort::value_range;
      if (value != mode_) {
        previous_mode_ = mode_of_operation_display();
        mode_set_ns_ = now_ns;
        // The new mode starts from where the axis is, at rest in the new mode's terms.
        const MotionSample here = current_motion(now_ns);
        profile_.hold(here.position);
        csp_hold(now_ns, here.position);
      }
      mode_ = static_cast<std::int8_t>(value);
      return 0;
    case 0x60C2:
      if (sub == 1) {
        if (raw == 0) return sdo_abort::value_too_low;
        interpolation_value_ = static_cast<std::uint8_t>(raw);
      } else {
        const auto index = static_cast<std::int8_t>(raw);
        if (index < -6 || index > 0) return sdo_abort::value_range;  // 1 us .. 255 s
        interpolation_index_ = index;
      }
      return 0;
    case 0x6065:
      following_error_window_ = raw;
      return 0;
    case 0x6067:
      position_window_ = raw;
      return 0;
    case 0x607A:
      if (value < min_position_limit_) return sdo_abort::value_too_low;
      if (value > max_position_limit_) return sdo_abort::value_too_high;
      target_position_ = value;
      if (in_csp()) csp_command(now_ns);
      return 0;
    case 0x607D:
      // Min > max is not refused: the two are written one at a time and may cross on the way.
      (sub == 1 ? min_position_limit_ : max_position_limit_) = value;
      return 0;
    case 0x607F:
    case 0x6081:
    case 0x6083:
    case 0x6084:
      // Zero would stall every move forever; a drive refuses it rather than hang the host.
      if (raw == 0) return sdo_abort::value_too_low;
      (index == 0x607F   ? max_profile_velocity_
       : index == 0x6081 ? profile_velocity_
       : index == 0x6083 ? profile_acceleration_
                         : profile_deceleration_) = raw;
      return 0;
    default:
      return sdo_abort::unsupported_access;
  }
}

}  // namespace serpentine::canopen
