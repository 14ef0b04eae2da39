// serpentine._core.canopen, part: the plan executor (Controller), its configuration, statistics and faults,
// and the history of what it told its observer, drained by Python after each call (docs/design.md §9).

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <list>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "bind_canopen_common.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::python::canopen_binding {

// --- the controller ----------------------------------------------------------------------------

/// What the controller told its observer, kept for Python to drain after each call: calling
/// Python from inside the controller's noexcept members would turn a Python exception into
/// std::terminate.
struct ControllerEvent {
  enum class Kind : std::uint8_t { step_completed, fault_raised, phase_changed, note };
  Kind kind;
  std::int64_t time_ns;
  int step;
  co::ControllerPhase phase;
  co::DriveNote note{};
};

class EventRecorder final : public co::ControllerObserver {
 public:
  std::vector<ControllerEvent> events;
  void step_completed(int step, std::int64_t now_ns) noexcept override {
    push({ControllerEvent::Kind::step_completed, now_ns, step, co::ControllerPhase::idle});
  }
  void fault_raised(const co::Fault& fault) noexcept override {
    push({ControllerEvent::Kind::fault_raised, fault.time_ns, fault.step, fault.phase});
  }
  void phase_changed(co::ControllerPhase phase, std::int64_t now_ns) noexcept override {
    push({ControllerEvent::Kind::phase_changed, now_ns, -1, phase});
  }
  void note(const co::DriveNote& n) noexcept override {
    push({ControllerEvent::Kind::note, n.time_ns, -1, co::ControllerPhase::configuring, n});
  }

 private:
  void push(const ControllerEvent& e) noexcept {
    try {
      events.push_back(e);
    } catch (...) {  // out of memory: an event is lost, the controller is not
    }
  }
};

/// The controller with what it refers to: the plan it read (as the executable reads it), its
/// observer, and the texts it was given as reasons (it keeps pointers to them).
struct ControllerHandle {
  Plan plan;
  EventRecorder recorder;
  std::list<std::string> reasons;
  std::unique_ptr<co::Controller> controller;

  const char* keep(const std::string& why) {
    reasons.push_back(why);
    return reasons.back().c_str();
  }
  co::Controller& get() { return *controller; }
};

std::unique_ptr<ControllerHandle> make_controller(const std::string& plan_text,
                                                  const co::ControllerConfig& config,
                                                  const Manipulator* expected, bool verify_arrangements) {
  auto handle = std::make_unique<ControllerHandle>();
  std::istringstream in(plan_text);
  PlanReadOptions options;
  options.expected = expected;
  options.verify_arrangements = verify_arrangements;
  const PlanError error = read_plan(in, handle->plan, options);
  if (!error.ok()) throw py::value_error("plan: " + error.what());
  handle->controller =
      std::make_unique<co::Controller>(co::set_point_table(handle->plan), config, &handle->recorder);
  return handle;
}

std::string describe(const co::Fault& f) {
  char text[512];
  const std::size_t n = co::describe_fault(f, text, sizeof text);
  return std::string(text, n);
}

void check_axis(const co::Controller& c, long long axis) {
  if (axis < 0 || axis >= c.axes())
    throw py::index_error("axis: expected 0.." + std::to_string(c.axes() - 1) + ", got " +
                          std::to_string(axis));
}

template <typename T>
void controller_field(py::class_<co::ControllerConfig>& cls, const char* name, T co::ControllerConfig::*field,
                      long long lo, long long hi, const char* doc) {
  cls.def_property(
      name, [field](const co::ControllerConfig& c) { return c.*field; },
      [field, name, lo, hi](co::ControllerConfig& c, long long v) { c.*field = checked<T>(name, v, lo, hi); },
      doc);
}

void bind_controller(py::module_& m) {
  py::enum_<co::FaultClass>(m, "FaultClass", "What stopped a run (the first fault wins).")
      .value("none", co::FaultClass::none)
      .value("heartbeat_missing", co::FaultClass::heartbeat_missing)
      .value("emcy", co::FaultClass::emcy)
      .value("drive_fault", co::FaultClass::drive_fault)
      .value("following_error", co::FaultClass::following_error)
      .value("sdo_abort", co::FaultClass::sdo_abort)
      .value("sdo_timeout", co::FaultClass::sdo_timeout)
      .value("bus_error", co::FaultClass::bus_error)
      .value("tx_queue_full", co::FaultClass::tx_queue_full)
      .value("unexpected_boot_up", co::FaultClass::unexpected_boot_up)
      .value("step_overrun", co::FaultClass::step_overrun)
      .value("bring_up", co::FaultClass::bring_up)
      .value("set_point_refused", co::FaultClass::set_point_refused)
      .value("start_mismatch", co::FaultClass::start_mismatch)
      .value("pdo_timeout", co::FaultClass::pdo_timeout)
      .value("history", co::FaultClass::history)
      .value("operator_stop", co::FaultClass::operator_stop);
  m.def("fault_class_name", &co::fault_class_name, py::arg("kind"), "'heartbeat missing', 'EMCY', ...");

  py::enum_<co::Reaction>(m, "Reaction", "The safe reaction to a fault.")
      .value("none", co::Reaction::none, "before NMT start: nothing can move")
      .value("quick_stop", co::Reaction::quick_stop, "controlword 0x02 on every axis")
      .value("halt", co::Reaction::halt, "controlword 0x10F on every axis (operator stop, history)");
  m.def("reaction_name", &co::reaction_name, py::arg("reaction"));
  m.def("reaction_of", &co::reaction_of, py::arg("kind"),
        "The reaction of a fault class once drives are started.");

  py::enum_<co::BusEvent>(m, "BusEvent", "What a bus backend reports besides frames.")
      .value("bus_off", co::BusEvent::bus_off)
      .value("error_passive", co::BusEvent::error_passive)
      .value("error_warning", co::BusEvent::error_warning)
      .value("controller_overflow", co::BusEvent::controller_overflow)
      .value("protocol_violation", co::BusEvent::protocol_violation)
      .value("no_ack", co::BusEvent::no_ack)
      .value("transceiver", co::BusEvent::transceiver)
      .value("restarted", co::BusEvent::restarted)
      .value("closed", co::BusEvent::closed)
      .value("io_error", co::BusEvent::io_error)
      .value("other", co::BusEvent::other);
  m.def("bus_event_is_fatal", &co::bus_event_is_fatal, py::arg("event"), "Whether the event stops the arm.");

  py::enum_<co::ControllerPhase>(m, "ControllerPhase", "Where the controller is in a run.")
      .value("idle", co::ControllerPhase::idle)
      .value("pre_operational", co::ControllerPhase::pre_operational)
      .value("configuring", co::ControllerPhase::configuring)
      .value("starting", co::ControllerPhase::starting)
      .value("enabling", co::ControllerPhase::enabling)
      .value("profiles", co::ControllerPhase::profiles)
      .value("moving", co::ControllerPhase::moving)
      .value("streaming", co::ControllerPhase::streaming)
      .value("holding", co::ControllerPhase::holding)
      .value("disarming", co::ControllerPhase::disarming)
      .value("completed", co::ControllerPhase::completed)
      .value("stopping", co::ControllerPhase::stopping)
      .value("stopped", co::ControllerPhase::stopped);
  m.def("phase_name", &co::phase_name, py::arg("phase"));

  py::enum_<co::MotionMode>(m, "MotionMode", "How the steps run on the drives (docs/design.md §9, §15).")
      .value("profile_position", co::MotionMode::profile_position,
             "stop-and-go: one profile position move per step (0x6060 = 1)")
      .value("continuous", co::MotionMode::continuous,
             "cyclic synchronous position (0x6060 = 8): a streamed set-point every SYNC");

  py::enum_<co::ControllerStatus>(m, "ControllerStatus", "What tick reports.")
      .value("running", co::ControllerStatus::running)
      .value("completed", co::ControllerStatus::completed, "every step done, drives disarmed")
      .value("stopped", co::ControllerStatus::stopped, "a fault or an operator stop: see Controller.fault");

  py::class_<co::Fault>(m, "Fault",
                        "What went wrong, with the numbers a person needs; str() puts it into words.")
      .def(py::init<>(), "No fault.")
      .def_readonly("kind", &co::Fault::kind)
      .def_readonly("axis", &co::Fault::axis, "-1 when no axis is at fault.")
      .def_readonly("node", &co::Fault::node, "0 when no axis is at fault.")
      .def_readonly("step", &co::Fault::step, "The step being run, -1 during the bring-up.")
      .def_readonly("phase", &co::Fault::phase)
      .def_readonly("time_ns", &co::Fault::time_ns)
      .def_readonly("code", &co::Fault::code, "EMCY code, SDO abort code, statusword, ... (see the kind).")
      .def_readonly("extra", &co::Fault::extra)
      .def_readonly("index", &co::Fault::index, "SDO object, when one is involved.")
      .def_readonly("sub", &co::Fault::sub)
      .def_readonly("value", &co::Fault::value)
      .def_readonly("expected", &co::Fault::expected)
      .def_readonly("elapsed_ns", &co::Fault::elapsed_ns)
      .def_property_readonly("detail", [](const co::Fault& f) { return std::string(f.detail); })
      .def_readonly("reaction", &co::Fault::reaction)
      .def("__bool__", [](const co::Fault& f) { return static_cast<bool>(f); })
      .def_property_readonly("description", &describe, "The fault in words.")
      .def("__str__", &describe)
      .def("__repr__", [](const co::Fault& f) { return "Fault(" + describe(f) + ")"; });

  py::class_<co::ControllerStats>(m, "ControllerStats", "Counters of a run.")
      .def_readonly("frames_sent", &co::ControllerStats::frames_sent)
      .def_readonly("frames_received", &co::ControllerStats::frames_received)
      .def_readonly("syncs_sent", &co::ControllerStats::syncs_sent)
      .def_readonly("rpdos_sent", &co::ControllerStats::rpdos_sent)
      .def_readonly("sdo_requests_sent", &co::ControllerStats::sdo_requests_sent)
      .def_readonly("nmt_sent", &co::ControllerStats::nmt_sent)
      .def_readonly("heartbeats_sent", &co::ControllerStats::heartbeats_sent)
      .def_readonly("tpdos_received", &co::ControllerStats::tpdos_received)
      .def_readonly("sdo_responses_received", &co::ControllerStats::sdo_responses_received)
      .def_readonly("emcys_received", &co::ControllerStats::emcys_received)
      .def_readonly("emcy_resets", &co::ControllerStats::emcy_resets)
      .def_readonly("heartbeats_received", &co::ControllerStats::heartbeats_received)
      .def_readonly("ignored_frames", &co::ControllerStats::ignored_frames)
      .def_readonly("tx_blocked", &co::ControllerStats::tx_blocked, "ENOBUFS answers, retried.")
      .def_readonly("max_tx_queue", &co::ControllerStats::max_tx_queue)
      .def_readonly("bus_events", &co::ControllerStats::bus_events)
      .def_readonly("suppressed_faults", &co::ControllerStats::suppressed_faults, "Faults after the first.")
      .def_readonly("sdo_writes_skipped", &co::ControllerStats::sdo_writes_skipped,
                    "Profile values the drive already had.")
      .def_readonly("max_following_error", &co::ControllerStats::max_following_error,
                    "Counts, continuous: the largest |0x6064 - set-point of the SYNC before| seen.");

  py::class_<co::ControllerConfig> cfg(m, "ControllerConfig",
                                       "Timing and policy of a run; times in ns unless the name says ms.");
  cfg.def(py::init([](const py::kwargs& kwargs) {
            co::ControllerConfig c;
            py::object self = py::cast(c);
            for (const auto& item : kwargs) {
              const std::string key = item.first.cast<std::string>();
              if (!py::hasattr(self, key.c_str()) || key.rfind("_", 0) == 0 || key == "validation_error")
                throw py::type_error("ControllerConfig: unknown field '" + key + "'");
              self.attr(key.c_str()) = item.second;
            }
            return self.cast<co::ControllerConfig>();
          }),
          "A configuration: the defaults, with any field given as a keyword.");
  controller_field(cfg, "host_node_id", &co::ControllerConfig::host_node_id, 1, co::max_node_id,
                   "Our node id: our heartbeat is 0x700 + this.");
  controller_field(cfg, "sync_period_ns", &co::ControllerConfig::sync_period_ns, 0, i64_max,
                   "SYNC period, and so TPDO1 of every drive.");
  controller_field(cfg, "host_heartbeat_ms", &co::ControllerConfig::host_heartbeat_ms, 0, 0xFFFF,
                   "Our heartbeat period.");
  controller_field(cfg, "drive_heartbeat_ms", &co::ControllerConfig::drive_heartbeat_ms, 0, 0xFFFF,
                   "0x1017 of every drive.");
  controller_field(cfg, "drive_consumer_ms", &co::ControllerConfig::drive_consumer_ms, 0, 0xFFFF,
                   "0x1016:1 of every drive: our heartbeat within this.");
  controller_field(cfg, "settle_ns", &co::ControllerConfig::settle_ns, 0, i64_max,
                   "Wait after NMT enter pre-operational.");
  controller_field(cfg, "sdo_timeout_ns", &co::ControllerConfig::sdo_timeout_ns, 0, i64_max,
                   "Per expedited transfer.");
  controller_field(cfg, "state_timeout_ns", &co::ControllerConfig::state_timeout_ns, 0, i64_max,
                   "Per FSA transition; also the first TPDO1.");
  controller_field(cfg, "pdo_timeout_ns", &co::ControllerConfig::pdo_timeout_ns, 0, i64_max,
                   "TPDO1 silence while SYNCs go out.");
  controller_field(cfg, "set_point_timeout_ns", &co::ControllerConfig::set_point_timeout_ns, 0, i64_max,
                   "New set-point -> acknowledge.");
  controller_field(cfg, "step_margin_ns", &co::ControllerConfig::step_margin_ns, 0, i64_max,
                   "Step deadline: duration + tolerance + this (+ the fraction).");
  cfg.def_readwrite("step_margin_fraction", &co::ControllerConfig::step_margin_fraction,
                    "Step deadline: ... + this fraction of the duration.");
  controller_field(cfg, "tx_deadline_ns", &co::ControllerConfig::tx_deadline_ns, 0, i64_max,
                   "ENOBUFS retried this long.");
  controller_field(cfg, "stop_timeout_ns", &co::ControllerConfig::stop_timeout_ns, 0, i64_max,
                   "Standstill after a fault confirmed within this.");
  controller_field(cfg, "record_timeout_ns", &co::ControllerConfig::record_timeout_ns, 0, i64_max,
                   "hold_after_step: step_recorded within this.");
  controller_field(cfg, "target_window", &co::ControllerConfig::target_window, 0, i32_max,
                   "Counts: |actual - target| for a step to be done.");
  controller_field(cfg, "start_window", &co::ControllerConfig::start_window, 0, i32_max,
                   "Counts: the drives must be this near step 0.");
  cfg.def_readwrite("approach_start", &co::ControllerConfig::approach_start,
                    "Move to step 0 instead of requiring the drives to be there.");
  cfg.def_readwrite("approach_speed_fraction", &co::ControllerConfig::approach_speed_fraction,
                    "Of the drive limits, for the approach move.");
  cfg.def_readwrite("hold_after_step", &co::ControllerConfig::hold_after_step,
                    "Wait for step_recorded(k) before step k + 1.");
  cfg.def_readwrite("disarm_at_end", &co::ControllerConfig::disarm_at_end,
                    "0x1016:1 = 0 and NMT pre-operational when done.");
  cfg.def_property(
      "last_step", [](const co::ControllerConfig& c) { return c.last_step; },
      [](co::ControllerConfig& c, long long v) { c.last_step = checked<int>("last_step", v, -1, i32_max); },
      "Run steps 0..last_step (-1: all).");
  controller_field(cfg, "mode_timeout_ns", &co::ControllerConfig::mode_timeout_ns, 0, i64_max,
                   "0x6061 polled until it shows profile position, this long.");
  controller_field(cfg, "quick_stop_option", &co::ControllerConfig::quick_stop_option, 0, 7,
                   "0x605A written at bring-up (2: quick stop ramp, then switch on disabled).");
  cfg.def_readwrite("quick_stop_deceleration_factor", &co::ControllerConfig::quick_stop_deceleration_factor,
                    "0x6085 = this x the drive's max acceleration.");
  controller_field(cfg, "abort_connection_option", &co::ControllerConfig::abort_connection_option, 0, 3,
                   "0x6007: what a drive does when it loses our heartbeat (3: quick stop).");
  cfg.def_readwrite("standstill_velocity", &co::ControllerConfig::standstill_velocity,
                    "Counts/s: after a fault an axis stands still only when it moves at most this.");
  cfg.def_readwrite(
      "drives", &co::ControllerConfig::drives,
      "DriveSetup per node (PDO layout, objects from an EDS); other nodes: default PDOs, probed.");
  cfg.def_readwrite(
      "motion", &co::ControllerConfig::motion,
      "MotionMode: continuous asks every drive for CSP (0x6502 bit 7); one without it makes the\n"
      "whole run profile position (a note per such drive).");
  controller_field(cfg, "following_error_window", &co::ControllerConfig::following_error_window, 0, i32_max,
                   "Counts, continuous: 0x6065, and the controller's own |actual - set-point| check.");
  cfg.def_property(
      "stream_capacity", [](const co::ControllerConfig& c) { return c.stream.capacity; },
      [](co::ControllerConfig& c, long long v) {
        c.stream.capacity = checked<int>("stream_capacity", v, 0, 4096);
      },
      "Continuous: waypoints the set-point stream holds at once (its look-ahead window).");
  cfg.def_property(
      "stream_grid", [](const co::ControllerConfig& c) { return c.stream.grid; },
      [](co::ControllerConfig& c, long long v) { c.stream.grid = checked<int>("stream_grid", v, 0, 4096); },
      "Continuous: phase-plane grid points per segment.");
  cfg.def_property(
      "stream_margin", [](const co::ControllerConfig& c) { return c.stream.margin; },
      [](co::ControllerConfig& c, double v) { c.stream.margin = v; },
      "Continuous: share of every velocity and acceleration limit the stream uses, (0, 1].");
  cfg.def_readwrite("online", &co::ControllerConfig::online,
                    "Continuous: the waypoints come from push_waypoint(), not from the plan's rows.");
  cfg.def_property(
      "lookahead", [](const co::ControllerConfig& c) { return c.lookahead; },
      [](co::ControllerConfig& c, long long v) { c.lookahead = checked<int>("lookahead", v, 0, i32_max); },
      "Continuous with hold_after_step: no step past the last recorded + this is streamed.");
  cfg.def("validation_error", &co::ControllerConfig::validation_error,
          "Empty when usable, else what is wrong.");
  cfg.def("__copy__", [](const co::ControllerConfig& c) { return c; });
  cfg.def(
      "__deepcopy__", [](const co::ControllerConfig& c, const py::dict&) { return c; }, py::arg("memo"));

  py::class_<ControllerEvent> event(m, "ControllerEvent", "What the controller told its observer.");
  py::enum_<ControllerEvent::Kind>(event, "Kind")
      .value("step_completed", ControllerEvent::Kind::step_completed)
      .value("fault_raised", ControllerEvent::Kind::fault_raised)
      .value("phase_changed", ControllerEvent::Kind::phase_changed)
      .value("note", ControllerEvent::Kind::note);
  event.def_readonly("kind", &ControllerEvent::kind)
      .def_readonly("time_ns", &ControllerEvent::time_ns)
      .def_readonly("step", &ControllerEvent::step, "step_completed: the step; fault_raised: the step run.")
      .def_readonly("phase", &ControllerEvent::phase, "phase_changed: the new phase.")
      .def_property_readonly(
          "text",
          [](const ControllerEvent& e) {
            if (e.kind != ControllerEvent::Kind::note) return std::string();
            char text[256];
            co::describe_note(e.note, text, sizeof text);
            return std::string(text);
          },
          "note: what the bring-up found, in words (bring_up.hpp).")
      .def_property_readonly(
          "node", [](const ControllerEvent& e) { return e.note.node; }, "note: the node.")
      .def_property_readonly(
          "routine", [](const ControllerEvent& e) { return co::note_is_routine(e.note); },
          "note: what a healthy bring-up always says (a PDO written, a zero error register).")
      .def("__repr__", [](const ControllerEvent& e) {
        const char* kind = e.kind == ControllerEvent::Kind::step_completed ? "step_completed"
                           : e.kind == ControllerEvent::Kind::fault_raised ? "fault_raised"
                           : e.kind == ControllerEvent::Kind::note         ? "note"
                                                                           : "phase_changed";
        return std::string("ControllerEvent(") + kind + ", step " + std::to_string(e.step) + ", " +
               co::phase_name(e.phase) + ", " + std::to_string(e.time_ns) + " ns)";
      });

  py::class_<ControllerHandle>(
      m, "Controller",
      "The sans-IO plan executor of the serpentine-can executable: frames and time in (start, receive,\n"
      "bus_event, tick), frames out (tx_front / tx_pop / tx_blocked). It reads the plan text with the C++\n"
      "reader, as the executable does. Observer calls are queued: take them with events().")
      .def(py::init(&make_controller), py::arg("plan_text"),
           py::arg_v("config", co::ControllerConfig{}, "ControllerConfig()"), py::arg("expected") = nullptr,
           py::arg("verify_arrangements") = true,
           "ValueError for a plan the C++ reader refuses (line, field, reason) or a configuration or plan "
           "the\n"
           "controller cannot run. `expected` (a Model) refuses a plan made for another arm.")
      .def(
          "start", [](ControllerHandle& h, std::int64_t now_ns) { h.get().start(now_ns); }, py::arg("now_ns"),
          "Begins the bring-up.")
      .def(
          "receive",
          [](ControllerHandle& h, const co::CanFrame& f, std::int64_t now_ns) { h.get().receive(f, now_ns); },
          py::arg("frame"), py::arg("now_ns"), "A frame from the bus.")
      .def(
          "bus_event",
          [](ControllerHandle& h, co::BusEvent e, std::int64_t now_ns) { h.get().bus_event(e, now_ns); },
          py::arg("event"), py::arg("now_ns"),
          "An event of the bus backend (error frame, connection closed).")
      .def(
          "request_stop",
          [](ControllerHandle& h, std::int64_t now_ns, const std::string& why) {
            h.get().request_stop(now_ns, h.keep(why));
          },
          py::arg("now_ns"), py::arg("why") = "", "Operator stop: halt every axis and stop.")
      .def(
          "request_quick_stop",
          [](ControllerHandle& h, std::int64_t now_ns, const std::string& why) {
            h.get().request_quick_stop(now_ns, h.keep(why));
          },
          py::arg("now_ns"), py::arg("why") = "",
          "Operator quick stop: 0x02 on every axis (the fault reaction), then stop.")
      .def(
          "push_waypoint",
          [](ControllerHandle& h, const Array& targets) {
            require_shape("targets", targets, {h.get().axes()});
            return serpentine::status_name(
                h.get().push_waypoint(Eigen::Map<const Eigen::VectorXd>(targets.data(), targets.size())));
          },
          py::arg("targets"),
          "Online: one more waypoint (absolute counts per axis), step `waypoints`. Returns 'ok' or why\n"
          "not ('stream full: ...' push again later, 'waypoint equals the last one' no step, ...).")
      .def(
          "end_waypoints", [](ControllerHandle& h) { h.get().end_waypoints(); },
          "Online: no more waypoints for now; the axes stop at the last one, within the limits.")
      .def(
          "halt_motion", [](ControllerHandle& h) { h.get().halt_motion(); },
          "Online: brake along the path now, as hard as the limits allow.")
      .def(
          "resume_motion", [](ControllerHandle& h) { h.get().resume_motion(); },
          "Online: go on along the path after halt_motion().")
      .def(
          "finish", [](ControllerHandle& h, std::int64_t now_ns) { h.get().finish(now_ns); },
          py::arg("now_ns"),
          "Online: the session is over; at rest on the last waypoint, disarm and complete.")
      .def_property_readonly(
          "waypoints", [](ControllerHandle& h) { return h.get().waypoints(); },
          "Online: waypoints so far, the start included (the next push is this step).")
      .def_property_readonly(
          "streaming", [](ControllerHandle& h) { return h.get().streaming(); },
          "Online: step 0 done and waypoints are taken.")
      .def_property_readonly(
          "continuous", [](ControllerHandle& h) { return h.get().continuous(); },
          "After the bring-up: the steps stream in CSP (False: profile position, asked for or fallen back "
          "to).")
      .def_property_readonly(
          "stream_time", [](ControllerHandle& h) { return h.get().stream_time(); },
          "Continuous: the set-point stream's time, s.")
      .def_property_readonly(
          "braking", [](ControllerHandle& h) { return h.get().braking(); },
          "Continuous: a halt brakes through the stream.")
      .def(
          "set_point",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().set_point(static_cast<int>(a));
          },
          py::arg("axis"), "The last target (0x607A) sent to an axis, counts.")
      .def(
          "set_point_velocity",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().set_point_velocity(static_cast<int>(a));
          },
          py::arg("axis"), "Continuous: the stream's velocity of an axis at its last set-point, counts/s.")
      .def(
          "step_recorded", [](ControllerHandle& h, int step) { h.get().step_recorded(step); },
          py::arg("step"), "With hold_after_step: step `step` is durable; the next one may start.")
      .def(
          "history_failed",
          [](ControllerHandle& h, std::int64_t now_ns, const std::string& why) {
            h.get().history_failed(now_ns, h.keep(why));
          },
          py::arg("now_ns"), py::arg("why") = "", "The caller could not record a step: halt.")
      .def(
          "tick", [](ControllerHandle& h, std::int64_t now_ns) { return h.get().tick(now_ns); },
          py::arg("now_ns"),
          "Lets time pass: timeouts, SYNC, heartbeat, the state machine. Call once per cycle.")
      .def_property_readonly("tx_pending", [](ControllerHandle& h) { return h.get().tx_pending(); })
      .def_property_readonly("tx_size", [](ControllerHandle& h) { return h.get().tx_size(); })
      .def(
          "tx_front",
          [](ControllerHandle& h) {
            if (!h.get().tx_pending()) throw py::index_error("tx_front: the TX queue is empty");
            return h.get().tx_front();
          },
          "The oldest frame to send (IndexError when none).")
      .def(
          "tx_pop", [](ControllerHandle& h, std::int64_t now_ns) { h.get().tx_pop(now_ns); },
          py::arg("now_ns"), "The front frame went out.")
      .def(
          "tx_blocked", [](ControllerHandle& h, std::int64_t now_ns) { h.get().tx_blocked(now_ns); },
          py::arg("now_ns"),
          "The front frame was refused (ENOBUFS): it stays; past tx_deadline_ns it is a fault.")
      .def(
          "events",
          [](ControllerHandle& h) {
            std::vector<ControllerEvent> out;
            out.swap(h.recorder.events);
            return out;
          },
          "The observer calls since the last call, oldest first.")
      .def_property_readonly("status", [](ControllerHandle& h) { return h.get().status(); })
      .def_property_readonly("phase", [](ControllerHandle& h) { return h.get().phase(); })
      .def_property_readonly(
          "fault", [](ControllerHandle& h) { return h.get().fault(); }, "The first fault (a copy).")
      .def_property_readonly(
          "completed_step", [](ControllerHandle& h) { return h.get().completed_step(); },
          "The last step completed, -1 for none.")
      .def_property_readonly(
          "step", [](ControllerHandle& h) { return h.get().step(); },
          "The step being run (or last run), -1 during the bring-up.")
      .def_property_readonly("last_step", [](ControllerHandle& h) { return h.get().last_step(); })
      .def_property_readonly(
          "steps", [](ControllerHandle& h) { return h.plan.steps(); }, "Steps in the plan.")
      .def_property_readonly("axes", [](ControllerHandle& h) { return h.get().axes(); })
      .def_property_readonly(
          "stats", [](ControllerHandle& h) { return h.get().stats(); }, "ControllerStats (a copy).")
      .def_property_readonly("config", [](ControllerHandle& h) { return h.get().config(); })
      .def_property_readonly(
          "enabled_ns", [](ControllerHandle& h) { return h.get().enabled_ns(); },
          "When every drive was operation enabled, or -1.")
      .def_property_readonly("start_ns", [](ControllerHandle& h) { return h.get().start_ns(); })
      .def_property_readonly("axes_standing_still",
                             [](ControllerHandle& h) { return h.get().axes_standing_still(); })
      .def_property_readonly("standstill_confirmed",
                             [](ControllerHandle& h) { return h.get().standstill_confirmed(); })
      .def_property_readonly(
          "approach_duration", [](ControllerHandle& h) { return h.get().approach_duration(); },
          "Duration of the approach move (approach_start), s.")
      .def(
          "statusword",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().statusword(static_cast<int>(a));
          },
          py::arg("axis"), "The last TPDO1 statusword of an axis.")
      .def(
          "position",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().position(static_cast<int>(a));
          },
          py::arg("axis"), "The last TPDO1 position actual of an axis, counts.")
      .def(
          "controlword",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().controlword(static_cast<int>(a));
          },
          py::arg("axis"), "The last controlword sent to an axis.")
      .def(
          "consumer_sub",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().consumer_sub(static_cast<int>(a));
          },
          py::arg("axis"), "The 0x1016 sub-index our heartbeat entry went to (0: none).")
      .def(
          "node",
          [](ControllerHandle& h, long long a) {
            check_axis(h.get(), a);
            return h.get().node(static_cast<int>(a));
          },
          py::arg("axis"), "The node id of an axis.")
      .def(
          "target",
          [](ControllerHandle& h, long long step, long long a) {
            check_axis(h.get(), a);
            if (step < 0 || step >= h.plan.steps())
              throw py::index_error("step: expected 0.." + std::to_string(h.plan.steps() - 1) + ", got " +
                                    std::to_string(step));
            return h.plan.target(static_cast<Eigen::Index>(step), static_cast<Eigen::Index>(a));
          },
          py::arg("step"), py::arg("axis"), "The plan's target of an axis in a step, counts.")
      .def_property_readonly(
          "plan_duration", [](ControllerHandle& h) { return h.plan.duration; }, "Duration of every step, s.");
}

}  // namespace serpentine::python::canopen_binding
