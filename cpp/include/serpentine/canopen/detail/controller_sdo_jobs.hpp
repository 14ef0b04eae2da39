#pragma once
// Part of the Controller (controller.hpp): the SDO job list of each drive: expedited transfers run one at a
// time per drive, all drives in parallel, each with a check of its answer; optional objects skipped and
// noted. The bring-up, the profiles of each step and the SDO fault reaction all queue their transfers here.
// docs/design.md §5 (bring-up, object by object), §9 (sequence step 1).
// Member definitions only; include serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

inline void Controller::add_job(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                std::uint8_t size, JobCheck check, bool upload) noexcept {
  AxisState& x = axes_[a];
  if (x.job_count == x.jobs.size()) return;  // sized for the longest list below
  x.jobs[x.job_count++] = SdoJob{index, sub, size, upload, value, check};
}

inline void Controller::emit_note(const DriveNote& note) noexcept {
  if (observer_) observer_->note(note);
}

inline DriveNote Controller::axis_note(NoteKind kind, int a, std::uint16_t index,
                                       std::uint8_t sub) const noexcept {
  DriveNote n;
  n.kind = kind;
  n.axis = a;
  n.node = axes_[a].node;
  n.index = index;
  n.sub = sub;
  n.time_ns = now_ns_;
  return n;
}

// An object the drive may lack: left out (and noted) when its EDS does not list it, or lists it
// read-only for a write; else tried, and skipped on abort 0x06020000 / 0x06090011.
inline bool Controller::add_optional(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                     std::uint8_t size, JobCheck check, bool upload) noexcept {
  AxisState& x = axes_[a];
  if (x.setup && x.setup->objects.known) {
    const DictionaryEntry* e = x.setup->objects.find(index, sub);
    if (!e) {
      skipped(a, SdoJob{index, sub, size, upload, value, check, true}, 0);
      return false;
    }
    if (!upload && !e->writable()) {
      emit_note(axis_note(NoteKind::read_only, a, index, sub));
      return false;
    }
  }
  add_job(a, index, sub, value, size, check, upload);
  x.jobs[x.job_count - 1].optional = true;
  return true;
}

// What a skipped optional object means for the rest of the bring-up and the steps.
inline void Controller::skipped(int a, const SdoJob& job, std::uint32_t code) noexcept {
  AxisState& x = axes_[a];
  DriveNote n =
      axis_note(job.check == JobCheck::supported_modes ? NoteKind::modes_unchecked : NoteKind::skipped, a,
                job.index, job.sub);
  n.code = code;
  emit_note(n);
  if (job.index == object::profile_deceleration) x.has_deceleration = false;
  if (job.check == JobCheck::consumer_count ||
      (job.check == JobCheck::consumer_entry && job.sub == x.consumer_count))
    finish_heartbeat_jobs(a);
}

inline bool Controller::absent(std::uint32_t abort_code) noexcept {
  return abort_code == sdo_abort::no_object || abort_code == sdo_abort::no_sub_index;
}

inline bool Controller::all_jobs_done() const noexcept {
  for (const AxisState& x : axes_)
    if (x.job_next < x.job_count || x.job_issued) return false;
  return true;
}

inline void Controller::service_sdo(int a, std::int64_t now_ns) noexcept {
  AxisState& x = axes_[a];
  if (x.job_issued) {
    const SdoStatus status = x.sdo.tick(now_ns);
    if (status == SdoStatus::in_progress) return;
    const SdoJob& job = x.jobs[x.job_next];
    x.job_issued = false;
    if (status == SdoStatus::done) {
      ++x.job_next;
      job_done(a, job, x.sdo.value(), now_ns);
      return;
    }
    if (status == SdoStatus::aborted && phase_ == ControllerPhase::configuring) {
      const std::uint32_t code = x.sdo.abort_code();
      if (job.optional && (absent(code) || job.upload)) {  // a report we can do without
        ++x.job_next;
        skipped(a, job, code);
        return;
      }
      if (job.check == JobCheck::probe && !absent(code)) {  // it exists (no value to read yet, say)
        ++x.job_next;
        return;
      }
      const bool pdo = pdo_object_name(job.index) != nullptr;
      if ((job.check == JobCheck::probe && absent(code)) || pdo) {
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = pdo ? "the drive did not take the PDO configuration"
                       : "the drive lacks an object serpentine needs";
        f.index = job.index;
        f.sub = job.sub;
        f.value = code;
        fail(f, now_ns);
        return;
      }
    }
    if (fault_ && (job.check == JobCheck::error_register || job.check == JobCheck::error_code)) {
      ++x.job_next;  // a diagnosis after the fault: what the drive does not answer is left out
      return;
    }
    Fault f = axis_fault(status == SdoStatus::timed_out ? FaultClass::sdo_timeout : FaultClass::sdo_abort, a);
    f.index = job.index;
    f.sub = job.sub;
    f.code = x.sdo.abort_code();
    f.elapsed_ns = config_.sdo_timeout_ns;
    if (status == SdoStatus::protocol_error) f.detail = x.sdo.error_message();
    const bool tell_server = x.sdo.should_send_abort();
    const CanFrame abort = x.sdo.abort_frame();
    fail(f, now_ns);
    if (tell_server) enqueue(abort);  // after fail(), which empties the queue
    return;
  }
  if (x.job_next >= x.job_count) return;
  const SdoJob& job = x.jobs[x.job_next];
  if (job.check == JobCheck::mode_display && now_ns < x.poll_due_ns) return;  // polled, not hammered
  CanFrame request;
  const SdoStartError started =
      job.upload ? x.sdo.upload(job.index, job.sub, now_ns, request)
                 : x.sdo.download(job.index, job.sub, job.value, job.size, now_ns, request);
  if (started != SdoStartError::none) return;  // busy cannot happen: one job at a time
  x.job_issued = true;
  enqueue(request);
}

inline void Controller::job_done(int a, const SdoJob& job, std::uint32_t value,
                                 std::int64_t now_ns) noexcept {
  AxisState& x = axes_[a];
  switch (job.check) {
    case JobCheck::none:
      if (job.index == object::modes_of_operation && !job.upload)
        x.mode_deadline_ns = now_ns + config_.mode_timeout_ns;  // 0x6061 has this long to show it
      break;
    case JobCheck::device_type:
      if ((value & 0xFFFF) != 0x0192) {
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = "not a CiA 402 drive";
        f.index = object::device_type;
        f.code = value;
        f.extra = 0x0192;
        fail(f, now_ns);
      }
      break;
    case JobCheck::mode_display:
      if ((value & 0xFF) != run_mode()) {
        if (now_ns < x.mode_deadline_ns) {  // real drives take a while to switch: ask again
          --x.job_next;
          x.poll_due_ns = now_ns + config_.sync_period_ns;
          break;
        }
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = continuous_ ? "the drive did not take cyclic synchronous position mode"
                               : "the drive did not take profile position mode";
        f.elapsed_ns = config_.mode_timeout_ns;
        f.index = object::modes_of_operation_display;
        f.code = value;
        f.extra = run_mode();
        fail(f, now_ns);
      }
      break;
    case JobCheck::arm_heartbeat:
      x.armed = true;
      x.heartbeat.start(now_ns);
      break;
    case JobCheck::velocity:
      x.velocity = job.value;
      break;
    case JobCheck::acceleration:
      x.acceleration = job.value;
      break;
    case JobCheck::deceleration:
      x.deceleration = job.value;
      break;
    case JobCheck::reaction:
      x.reacted = true;
      break;
    case JobCheck::poll_statusword:
      x.polled_statusword = static_cast<std::uint16_t>(value);
      x.polled_status = true;
      break;
    case JobCheck::poll_position:
      x.polled_position_value = static_cast<std::int32_t>(value);
      x.polled_position = true;
      x.polled_ns = now_ns;
      break;
    case JobCheck::probe:
      break;
    case JobCheck::supported_modes:
      x.modes = value;
      x.modes_read = true;
      // Continuous: judged with every drive's answer (decide_motion).
      if (config_.motion == MotionMode::profile_position && !(value & 1u)) {
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = "the drive does not support profile position mode (0x6502 bit 0)";
        f.index = job.index;
        f.code = value;
        f.extra = 1;
        fail(f, now_ns);
      }
      break;
    case JobCheck::verify:
    case JobCheck::pdo_done: {
      const std::uint32_t mask = job.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * job.size)) - 1;
      if ((value & mask) != job.value) {
        Fault f = axis_fault(FaultClass::bring_up, a);
        f.detail = "the drive did not take the PDO configuration (read back)";
        f.index = job.index;
        f.sub = job.sub;
        f.code = value & mask;
        f.extra = job.value;
        fail(f, now_ns);
      } else if (job.check == JobCheck::pdo_done) {
        const bool receive = job.index == x.layout.rpdo_mapping();
        DriveNote n = axis_note(NoteKind::pdo_configured, a,
                                receive ? x.layout.rpdo_communication() : x.layout.tpdo_communication(), 1);
        n.value = receive ? x.layout.rpdo_cob_id(x.node) : x.layout.tpdo_cob_id(x.node);
        n.code = receive ? x.layout.rpdo_transmission : x.layout.tpdo_transmission;
        emit_note(n);
      }
      break;
    }
    case JobCheck::error_register:
    case JobCheck::error_code: {
      DriveNote n =
          axis_note(job.check == JobCheck::error_register ? NoteKind::error_register : NoteKind::error_code,
                    a, job.index, 0);
      n.value = value & (job.check == JobCheck::error_register ? 0xFFu : 0xFFFFu);
      emit_note(n);
      break;
    }
    case JobCheck::consumer_count:
      x.consumer_count =
          static_cast<std::uint8_t>(std::min<std::uint32_t>(value & 0xFF, max_consumer_entries));
      x.consumer_free = 0;
      if (x.consumer_count == 0) {
        finish_heartbeat_jobs(a);
        break;
      }
      for (std::uint8_t sub = 1; sub <= x.consumer_count; ++sub) {
        add_job(a, object::consumer_heartbeat_time, sub, 0, 4, JobCheck::consumer_entry, true);
        x.jobs[x.job_count - 1].optional = true;  // unreadable: not taken as free
      }
      break;
    case JobCheck::consumer_entry: {
      // Ours already (a previous session), or free (node 0 or time 0): the first one wins.
      const std::uint32_t node = (value >> 16) & 0xFF, ms = value & 0xFFFF;
      if (x.consumer_free == 0 && (node == config_.host_node_id || node == 0 || ms == 0))
        x.consumer_free = job.sub;
      if (node == config_.host_node_id) x.consumer_free = job.sub;  // never two entries for us
      if (job.sub == x.consumer_count) finish_heartbeat_jobs(a);
      break;
    }
  }
}

// The heartbeat consumer entry (in the free sub-index found, if any), then the producer, from
// whose confirmation on the drive's heartbeat is watched.
inline void Controller::finish_heartbeat_jobs(int a) noexcept {
  AxisState& x = axes_[a];
  if (x.consumer_free != 0) {
    x.consumer_sub = x.consumer_free;
    const std::uint32_t entry = consumer_heartbeat_entry(config_.host_node_id, config_.drive_consumer_ms);
    add_job(a, object::consumer_heartbeat_time, x.consumer_sub, entry, 4);
    DriveNote n = axis_note(NoteKind::consumer_entry, a, object::consumer_heartbeat_time, x.consumer_sub);
    n.value = entry;
    emit_note(n);
  } else if (x.consumer_count > 0) {
    DriveNote n = axis_note(NoteKind::consumer_full, a, object::consumer_heartbeat_time, 0);
    n.value = x.consumer_count;
    emit_note(n);
  }
  add_job(a, object::producer_heartbeat_time, 0, config_.drive_heartbeat_ms, 2, JobCheck::arm_heartbeat);
}

inline void Controller::add_pdo(int a, const PdoSequence& sequence) noexcept {
  for (std::size_t k = 0; k < sequence.size(); ++k) {
    const PdoTransfer& t = sequence[k];
    const JobCheck check = !t.upload                  ? JobCheck::none
                           : k + 1 == sequence.size() ? JobCheck::pdo_done
                                                      : JobCheck::verify;
    add_job(a, t.index, t.sub, t.value, t.size, check, t.upload);
  }
}

}  // namespace serpentine::canopen
