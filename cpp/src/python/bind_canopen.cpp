// The sans-IO CANopen core (docs/design.md §9) in the submodule serpentine._core.canopen: CAN frames,
// candump text, the CiA 301 / CiA 402 codecs, the CiA 402 drive simulator with its fault injection
// and the simulated network of drives. Time is an int of monotonic nanoseconds chosen by the
// caller, as in C++. serpentine.can is the Pythonic layer over this (python-can buses, plan runner,
// log decoding).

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

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/drive_simulator.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace py = pybind11;

namespace serpentine::python {
void bind_bring_up(py::module_& m);  // bind_bring_up.cpp
}

namespace serpentine::python {

namespace {

namespace co = serpentine::canopen;

// --- argument checks: ValueError naming the argument, what was expected and what came ------------

template <typename T>
T checked(const char* name, long long value, long long lo, long long hi) {
  if (value < lo || value > hi) {
    char text[200];
    if (hi > 999 && lo >= 0)
      std::snprintf(text, sizeof text, "%s: expected 0x%llX..0x%llX, got %lld", name, lo, hi, value);
    else
      std::snprintf(text, sizeof text, "%s: expected %lld..%lld, got %lld", name, lo, hi, value);
    throw py::value_error(text);
  }
  return static_cast<T>(value);
}

std::uint8_t node_of(long long node) { return checked<std::uint8_t>("node", node, 1, co::max_node_id); }
std::uint8_t u8_of(const char* name, long long v) { return checked<std::uint8_t>(name, v, 0, 0xFF); }
std::uint16_t u16_of(const char* name, long long v) { return checked<std::uint16_t>(name, v, 0, 0xFFFF); }
std::uint32_t u32_of(const char* name, long long v) {
  return checked<std::uint32_t>(name, v, 0, 0xFFFFFFFFLL);
}
std::int32_t i32_of(const char* name, long long v) {
  return checked<std::int32_t>(name, v, std::numeric_limits<std::int32_t>::min(),
                               std::numeric_limits<std::int32_t>::max());
}

/// Data bytes from bytes, bytearray, memoryview or a sequence of ints 0..255; at most 8.
std::vector<std::uint8_t> bytes_of(const char* name, const py::object& data) {
  std::vector<std::uint8_t> out;
  if (py::isinstance<py::bytes>(data) || py::isinstance<py::bytearray>(data) ||
      py::isinstance<py::memoryview>(data)) {
    const auto raw = py::reinterpret_steal<py::object>(PyBytes_FromObject(data.ptr()));
    if (!raw) throw py::error_already_set();
    const std::string s = raw.cast<std::string>();
    out.assign(s.begin(), s.end());
  } else if (py::isinstance<py::str>(data)) {
    throw py::type_error(std::string(name) + ": expected bytes or a sequence of ints 0..255, got str");
  } else {
    for (const py::handle item : data) out.push_back(u8_of(name, item.cast<long long>()));
  }
  if (out.size() > 8)
    throw py::value_error(std::string(name) + ": expected at most 8 bytes (classical CAN), got " +
                          std::to_string(out.size()));
  return out;
}

co::CanFrame make_frame(long long id, const py::object& data) {
  co::CanFrame frame;
  frame.id = checked<std::uint32_t>("id", id, 0, co::max_standard_id);
  const std::vector<std::uint8_t> bytes = bytes_of("data", data);
  frame.dlc = static_cast<std::uint8_t>(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) frame.data[i] = bytes[i];
  return frame;
}

py::bytes data_of(const co::CanFrame& f) {
  return py::bytes(reinterpret_cast<const char*>(f.data.data()), f.dlc <= 8 ? f.dlc : 8);
}

std::string hex_bytes(const std::uint8_t* data, std::size_t n) {
  std::string out;
  char b[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, i ? " %02X" : "%02X", data[i]);
    out += b;
  }
  return out;
}

std::string frame_repr(const co::CanFrame& f) {
  char id[16];
  std::snprintf(id, sizeof id, "0x%03X", f.id);
  const std::string data = hex_bytes(f.data.data(), f.dlc <= 8 ? f.dlc : 8);
  return std::string("CanFrame(") + id + ", [" + std::to_string(f.dlc) + "]" + (data.empty() ? "" : " ") +
         data + ")";
}

std::string hex(std::uint32_t value, int digits) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%0*X", digits, value);
  return text;
}

/// Every frame due by `now_ns`, however many there are (a DriveSimulator holds at most 64).
template <typename Source>
std::vector<co::CanFrame> collect_all(Source& source, std::int64_t now_ns) {
  std::vector<co::CanFrame> out;
  std::array<co::CanFrame, co::DriveSimulator::outbox_capacity> buffer;
  std::size_t n;
  while ((n = source.collect(now_ns, buffer.data(), buffer.size())) > 0)
    out.insert(out.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

/// A parsed candump line that owns its interface name (ParsedFrame's view points into the line).
struct ParsedLine {
  co::ParsedFrame parsed;
  std::string interface;
};

template <typename T, typename Decode>
py::object decoded(const co::CanFrame& frame, Decode decode) {
  T value;
  if (!decode(frame, value)) return py::none();
  return py::cast(value);
}

py::object optional_u16(const std::optional<std::uint16_t>& v) {
  return v ? py::object(py::int_(*v)) : py::none();
}

co::DriveSimulator& drive_at(co::DriveNetwork& net, long long i) {
  const long long n = static_cast<long long>(net.size());
  if (i < 0) i += n;
  if (i < 0 || i >= n)
    throw py::index_error("drive index: expected 0.." + std::to_string(n - 1) + " (or negative), got " +
                          std::to_string(i));
  return net[static_cast<std::size_t>(i)];
}

// --- DriveConfig: one checked property per field -------------------------------------------------

template <typename T>
void config_field(py::class_<co::DriveConfig>& cls, const char* name, T co::DriveConfig::*field, long long lo,
                  long long hi, const char* doc) {
  cls.def_property(
      name, [field](const co::DriveConfig& c) { return c.*field; },
      [field, name, lo, hi](co::DriveConfig& c, long long v) { c.*field = checked<T>(name, v, lo, hi); },
      doc);
}

constexpr long long i32_min = std::numeric_limits<std::int32_t>::min();
constexpr long long i32_max = std::numeric_limits<std::int32_t>::max();
constexpr long long u32_max = 0xFFFFFFFFLL;

void bind_config(py::module_& m) {
  py::class_<co::DriveConfig> cls(
      m, "DriveConfig",
      "What a simulated drive starts with (and returns to on an NMT reset node or a reboot).\n\n"
      "Units: positions in counts, velocities in counts/s, accelerations in counts/s^2, times in ns.");
  cls.def(
      py::init([](long long node_id, long long device_type, long long heartbeat_producer_ms,
                  long long consumer_heartbeat, long long mode_of_operation, long long initial_position,
                  long long profile_velocity, long long profile_acceleration, long long profile_deceleration,
                  long long max_profile_velocity, long long quick_stop_deceleration,
                  long long following_error_window, long long position_window, long long min_position_limit,
                  long long max_position_limit, long long fault_reaction_ns, co::PdoMap pdo_map) {
        co::DriveConfig c;
        c.pdo_map = pdo_map;
        c.node_id = checked<std::uint8_t>("node_id", node_id, 1, co::max_node_id);
        c.device_type = checked<std::uint32_t>("device_type", device_type, 0, u32_max);
        c.heartbeat_producer_ms =
            checked<std::uint16_t>("heartbeat_producer_ms", heartbeat_producer_ms, 0, 0xFFFF);
        c.consumer_heartbeat = checked<std::uint32_t>("consumer_heartbeat", consumer_heartbeat, 0, 0xFFFFFF);
        c.mode_of_operation = checked<std::int8_t>("mode_of_operation", mode_of_operation, -128, 127);
        c.initial_position = checked<std::int32_t>("initial_position", initial_position, i32_min, i32_max);
        c.profile_velocity = checked<std::uint32_t>("profile_velocity", profile_velocity, 0, u32_max);
        c.profile_acceleration =
            checked<std::uint32_t>("profile_acceleration", profile_acceleration, 0, u32_max);
        c.profile_deceleration =
            checked<std::uint32_t>("profile_deceleration", profile_deceleration, 0, u32_max);
        c.max_profile_velocity =
            checked<std::uint32_t>("max_profile_velocity", max_profile_velocity, 0, u32_max);
        c.quick_stop_deceleration =
            checked<std::uint32_t>("quick_stop_deceleration", quick_stop_deceleration, 1, u32_max);
        c.following_error_window =
            checked<std::uint32_t>("following_error_window", following_error_window, 0, u32_max);
        c.position_window = checked<std::uint32_t>("position_window", position_window, 0, u32_max);
        c.min_position_limit =
            checked<std::int32_t>("min_position_limit", min_position_limit, i32_min, i32_max);
        c.max_position_limit =
            checked<std::int32_t>("max_position_limit", max_position_limit, i32_min, i32_max);
        c.fault_reaction_ns = checked<std::int64_t>("fault_reaction_ns", fault_reaction_ns, 0,
                                                    std::numeric_limits<std::int64_t>::max());
        return c;
      }),
      py::kw_only(), py::arg("node_id") = 1, py::arg("device_type") = 0x00020192,
      py::arg("heartbeat_producer_ms") = 0, py::arg("consumer_heartbeat") = 0,
      py::arg("mode_of_operation") = 0, py::arg("initial_position") = 0,
      py::arg("profile_velocity") = 100'000, py::arg("profile_acceleration") = 1'000'000,
      py::arg("profile_deceleration") = 1'000'000, py::arg("max_profile_velocity") = 10'000'000,
      py::arg("quick_stop_deceleration") = 10'000'000, py::arg("following_error_window") = 10'000,
      py::arg("position_window") = 0, py::arg("min_position_limit") = i32_min,
      py::arg("max_position_limit") = i32_max, py::arg("fault_reaction_ns") = 1'000'000,
      py::arg("pdo_map") = co::PdoMap::factory,
      "A drive configuration; every field is a keyword, checked against its CANopen range.");
  config_field(cls, "node_id", &co::DriveConfig::node_id, 1, co::max_node_id, "CANopen node id, 1..127.");
  config_field(cls, "device_type", &co::DriveConfig::device_type, 0, u32_max,
               "0x1000; default 0x00020192 (CiA 402 servo drive).");
  config_field(cls, "heartbeat_producer_ms", &co::DriveConfig::heartbeat_producer_ms, 0, 0xFFFF,
               "0x1017 at power-on, ms (0 = no heartbeat).");
  config_field(cls, "consumer_heartbeat", &co::DriveConfig::consumer_heartbeat, 0, 0xFFFFFF,
               "0x1016:1 at power-on: node << 16 | ms (0 = not monitored).");
  config_field(cls, "mode_of_operation", &co::DriveConfig::mode_of_operation, -128, 127,
               "0x6060 at power-on (0 = none, 1 = profile position).");
  config_field(cls, "initial_position", &co::DriveConfig::initial_position, i32_min, i32_max,
               "Position at power-on, counts; kept over reboots (an absolute encoder).");
  config_field(cls, "profile_velocity", &co::DriveConfig::profile_velocity, 0, u32_max, "0x6081, counts/s.");
  config_field(cls, "profile_acceleration", &co::DriveConfig::profile_acceleration, 0, u32_max,
               "0x6083, counts/s^2.");
  config_field(cls, "profile_deceleration", &co::DriveConfig::profile_deceleration, 0, u32_max,
               "0x6084, counts/s^2.");
  config_field(cls, "max_profile_velocity", &co::DriveConfig::max_profile_velocity, 0, u32_max,
               "0x607F, counts/s.");
  config_field(cls, "quick_stop_deceleration", &co::DriveConfig::quick_stop_deceleration, 1, u32_max,
               "Quick stop ramp, counts/s^2.");
  config_field(cls, "following_error_window", &co::DriveConfig::following_error_window, 0, u32_max,
               "0x6065, counts; 0xFFFFFFFF switches monitoring off.");
  config_field(cls, "position_window", &co::DriveConfig::position_window, 0, u32_max,
               "|actual - target| within which the target counts as reached, counts.");
  config_field(cls, "min_position_limit", &co::DriveConfig::min_position_limit, i32_min, i32_max,
               "0x607D:1 at power-on, counts.");
  config_field(cls, "max_position_limit", &co::DriveConfig::max_position_limit, i32_min, i32_max,
               "0x607D:2 at power-on, counts.");
  cls.def_property(
      "fault_reaction_ns", [](const co::DriveConfig& c) { return c.fault_reaction_ns; },
      [](co::DriveConfig& c, long long v) {
        c.fault_reaction_ns =
            checked<std::int64_t>("fault_reaction_ns", v, 0, std::numeric_limits<std::int64_t>::max());
      },
      "Time spent in fault reaction active, ns.");
  config_field(cls, "consumer_entries", &co::DriveConfig::consumer_entries, 1, 4, "0x1016:0, 1..4.");
  config_field(cls, "other_consumer", &co::DriveConfig::other_consumer, 0, 0xFFFFFF,
               "0x1016:2 at power-on (another node watched): node << 16 | ms.");
  config_field(cls, "supported_modes", &co::DriveConfig::supported_modes, 0, u32_max,
               "0x6502; bit 0 = profile position.");
  config_field(cls, "mode_switch_ns", &co::DriveConfig::mode_switch_ns, 0,
               std::numeric_limits<std::int64_t>::max(), "0x6061 follows 0x6060 this much later, ns.");
  cls.def_readwrite("pdo_map", &co::DriveConfig::pdo_map,
                    "The PDOs it starts with (PdoMap.factory: as shipped).");
  cls.def_property(
      "absent_objects",
      [](const co::DriveConfig& c) {
        std::vector<int> out;
        for (const std::uint16_t index : c.absent_objects)
          if (index) out.push_back(index);
        return out;
      },
      [](co::DriveConfig& c, const std::vector<long long>& indices) {
        if (indices.size() > c.absent_objects.size())
          throw py::value_error("absent_objects: at most " + std::to_string(c.absent_objects.size()) +
                                " objects");
        c.absent_objects.fill(0);
        for (std::size_t k = 0; k < indices.size(); ++k)
          c.absent_objects[k] = checked<std::uint16_t>("absent_objects", indices[k], 1, 0xFFFF);
      },
      "Objects this drive lacks (it answers abort 0x06020000), e.g. [0x607F, 0x605A].");
  cls.def("__copy__", [](const co::DriveConfig& c) { return c; });
  cls.def(
      "__deepcopy__", [](const co::DriveConfig& c, const py::dict&) { return c; }, py::arg("memo"));
  cls.def("__repr__", [](const co::DriveConfig& c) {
    return "DriveConfig(node_id=" + std::to_string(c.node_id) +
           ", heartbeat_producer_ms=" + std::to_string(c.heartbeat_producer_ms) +
           ", consumer_heartbeat=" + hex(c.consumer_heartbeat, 6) +
           ", initial_position=" + std::to_string(c.initial_position) + ")";
  });
}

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

constexpr long long i64_max = std::numeric_limits<std::int64_t>::max();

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
  m.def("bus_event_name", &co::bus_event_name, py::arg("event"));
  m.def("bus_event_is_fatal", &co::bus_event_is_fatal, py::arg("event"), "Whether the event stops the arm.");

  py::enum_<co::ControllerPhase>(m, "ControllerPhase", "Where the controller is in a run.")
      .value("idle", co::ControllerPhase::idle)
      .value("pre_operational", co::ControllerPhase::pre_operational)
      .value("configuring", co::ControllerPhase::configuring)
      .value("starting", co::ControllerPhase::starting)
      .value("enabling", co::ControllerPhase::enabling)
      .value("profiles", co::ControllerPhase::profiles)
      .value("moving", co::ControllerPhase::moving)
      .value("holding", co::ControllerPhase::holding)
      .value("disarming", co::ControllerPhase::disarming)
      .value("completed", co::ControllerPhase::completed)
      .value("stopping", co::ControllerPhase::stopping)
      .value("stopped", co::ControllerPhase::stopped);
  m.def("phase_name", &co::phase_name, py::arg("phase"));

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
                    "Profile values the drive already had.");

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
  cfg.def_readwrite(
      "drives", &co::ControllerConfig::drives,
      "DriveSetup per node (PDO layout, objects from an EDS); other nodes: default PDOs, probed.");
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

}  // namespace

void bind_canopen(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "canopen",
      "The sans-IO CANopen core: CAN frames, candump text, CiA 301 / CiA 402 codecs, and a CiA 402 drive\n"
      "simulator with fault injection. Times are ints of monotonic nanoseconds chosen by the caller.");
  bind_bring_up(m);

  // --- enums ------------------------------------------------------------------------------------
  py::enum_<co::CobFunction>(m, "CobFunction", "What a COB id is, by the predefined connection set.")
      .value("nmt", co::CobFunction::nmt)
      .value("sync", co::CobFunction::sync)
      .value("emcy", co::CobFunction::emcy)
      .value("tpdo1", co::CobFunction::tpdo1)
      .value("tpdo2", co::CobFunction::tpdo2)
      .value("tpdo3", co::CobFunction::tpdo3)
      .value("tpdo4", co::CobFunction::tpdo4)
      .value("rpdo1", co::CobFunction::rpdo1)
      .value("rpdo2", co::CobFunction::rpdo2)
      .value("rpdo3", co::CobFunction::rpdo3)
      .value("rpdo4", co::CobFunction::rpdo4)
      .value("sdo_tx", co::CobFunction::sdo_tx, "server -> client: a drive's SDO answer (0x580 + node)")
      .value("sdo_rx", co::CobFunction::sdo_rx, "client -> server: the host's SDO request (0x600 + node)")
      .value("heartbeat", co::CobFunction::heartbeat)
      .value("other", co::CobFunction::other, "TIME, LSS, or an id that names no node");

  py::enum_<co::NmtCommand>(m, "NmtCommand", "NMT commands (first byte of an id 0x000 frame).")
      .value("start", co::NmtCommand::start)
      .value("stop", co::NmtCommand::stop)
      .value("enter_pre_operational", co::NmtCommand::enter_pre_operational)
      .value("reset_node", co::NmtCommand::reset_node)
      .value("reset_communication", co::NmtCommand::reset_communication);

  py::enum_<co::NmtState>(m, "NmtState", "NMT state byte of a heartbeat.")
      .value("boot_up", co::NmtState::boot_up)
      .value("stopped", co::NmtState::stopped)
      .value("operational", co::NmtState::operational)
      .value("pre_operational", co::NmtState::pre_operational);

  py::enum_<co::DriveState>(m, "DriveState", "CiA 402 drive state, as the statusword codes it.")
      .value("not_ready_to_switch_on", co::DriveState::not_ready_to_switch_on)
      .value("switch_on_disabled", co::DriveState::switch_on_disabled)
      .value("ready_to_switch_on", co::DriveState::ready_to_switch_on)
      .value("switched_on", co::DriveState::switched_on)
      .value("operation_enabled", co::DriveState::operation_enabled)
      .value("quick_stop_active", co::DriveState::quick_stop_active)
      .value("fault_reaction_active", co::DriveState::fault_reaction_active)
      .value("fault", co::DriveState::fault)
      .value("unknown", co::DriveState::unknown, "a statusword matching no pattern");

  py::enum_<co::ParseError>(m, "ParseError", "Why a candump line was refused.")
      .value("none", co::ParseError::none)
      .value("empty_line", co::ParseError::empty_line)
      .value("bad_timestamp", co::ParseError::bad_timestamp)
      .value("missing_interface", co::ParseError::missing_interface)
      .value("missing_id", co::ParseError::missing_id)
      .value("bad_id", co::ParseError::bad_id)
      .value("extended_id", co::ParseError::extended_id)
      .value("remote_frame", co::ParseError::remote_frame)
      .value("fd_frame", co::ParseError::fd_frame)
      .value("bad_dlc", co::ParseError::bad_dlc)
      .value("bad_data", co::ParseError::bad_data)
      .value("too_many_bytes", co::ParseError::too_many_bytes)
      .value("dlc_mismatch", co::ParseError::dlc_mismatch)
      .value("trailing_characters", co::ParseError::trailing_characters);

  py::enum_<co::ReceiveStatus>(m, "ReceiveStatus", "What became of a frame offered to a simulated drive.")
      .value("accepted", co::ReceiveStatus::accepted)
      .value("ignored", co::ReceiveStatus::ignored, "not for this drive, or the drive is off")
      .value("dropped", co::ReceiveStatus::dropped, "lost on the way (injected)")
      .value("tx_queue_full", co::ReceiveStatus::tx_queue_full, "refused before it left the host (injected)");

  py::enum_<co::TxStatus>(m, "TxStatus",
                          "What a send on the simulated bus reports, as a SocketCAN write would.")
      .value("sent", co::TxStatus::sent)
      .value("queue_full", co::TxStatus::queue_full, "ENOBUFS: nothing was sent, try again later");

  // --- constants ----------------------------------------------------------------------------------
  m.attr("MAX_STANDARD_ID") = co::max_standard_id;
  m.attr("MAX_NODE_ID") = co::max_node_id;
  m.attr("RPDO1_LENGTH") = co::rpdo1_length;
  m.attr("TPDO1_LENGTH") = co::tpdo1_length;
  m.attr("OUTBOX_CAPACITY") = co::DriveSimulator::outbox_capacity;
  m.attr("SDO_DEFAULT_TIMEOUT_NS") = co::SdoClient::default_timeout_ns;
  {
    namespace o = co::object;
    py::dict objects;
    objects["device_type"] = o::device_type;
    objects["error_register"] = o::error_register;
    objects["consumer_heartbeat_time"] = o::consumer_heartbeat_time;
    objects["producer_heartbeat_time"] = o::producer_heartbeat_time;
    objects["controlword"] = o::controlword;
    objects["statusword"] = o::statusword;
    objects["modes_of_operation"] = o::modes_of_operation;
    objects["modes_of_operation_display"] = o::modes_of_operation_display;
    objects["position_actual"] = o::position_actual;
    objects["following_error_window"] = o::following_error_window;
    objects["target_position"] = o::target_position;
    objects["software_position_limit"] = o::software_position_limit;
    objects["max_profile_velocity"] = o::max_profile_velocity;
    objects["profile_velocity"] = o::profile_velocity;
    objects["profile_acceleration"] = o::profile_acceleration;
    objects["profile_deceleration"] = o::profile_deceleration;
    m.attr("OBJECT") = objects;

    namespace s = co::statusword;
    py::dict status;
    status["ready_to_switch_on"] = s::ready_to_switch_on;
    status["switched_on"] = s::switched_on;
    status["operation_enabled"] = s::operation_enabled;
    status["fault"] = s::fault;
    status["voltage_enabled"] = s::voltage_enabled;
    status["quick_stop"] = s::quick_stop;
    status["switch_on_disabled"] = s::switch_on_disabled;
    status["warning"] = s::warning;
    status["remote"] = s::remote;
    status["target_reached"] = s::target_reached;
    status["internal_limit_active"] = s::internal_limit_active;
    status["set_point_acknowledge"] = s::set_point_acknowledge;
    status["following_error"] = s::following_error;
    m.attr("STATUSWORD") = status;

    namespace c = co::controlword;
    py::dict control;
    control["switch_on_bit"] = c::switch_on_bit;
    control["enable_voltage_bit"] = c::enable_voltage_bit;
    control["quick_stop_bit"] = c::quick_stop_bit;
    control["enable_operation_bit"] = c::enable_operation_bit;
    control["new_set_point"] = c::new_set_point;
    control["change_set_immediately"] = c::change_set_immediately;
    control["relative"] = c::relative;
    control["fault_reset_bit"] = c::fault_reset_bit;
    control["halt"] = c::halt;
    control["shutdown"] = c::shutdown;
    control["switch_on"] = c::switch_on;
    control["enable_operation"] = c::enable_operation;
    control["disable_voltage"] = c::disable_voltage;
    control["quick_stop"] = c::quick_stop;
    control["fault_reset"] = c::fault_reset;
    m.attr("CONTROLWORD") = control;

    namespace e = co::emcy_code;
    py::dict emcy;
    emcy["error_reset"] = e::error_reset;
    emcy["generic"] = e::generic;
    emcy["continuous_over_current"] = e::continuous_over_current;
    emcy["short_circuit"] = e::short_circuit;
    emcy["dc_link_over_voltage"] = e::dc_link_over_voltage;
    emcy["dc_link_under_voltage"] = e::dc_link_under_voltage;
    emcy["can_overrun"] = e::can_overrun;
    emcy["can_error_passive"] = e::can_error_passive;
    emcy["heartbeat_error"] = e::heartbeat_error;
    emcy["recovered_from_bus_off"] = e::recovered_from_bus_off;
    emcy["can_id_collision"] = e::can_id_collision;
    emcy["pdo_length_error"] = e::pdo_length_error;
    emcy["pdo_length_exceeded"] = e::pdo_length_exceeded;
    emcy["rpdo_timeout"] = e::rpdo_timeout;
    emcy["following_error"] = e::following_error;
    emcy["reference_limit"] = e::reference_limit;
    m.attr("EMCY_CODE") = emcy;

    namespace a = co::sdo_abort;
    py::dict aborts;
    aborts["toggle_bit"] = a::toggle_bit;
    aborts["timeout"] = a::timeout;
    aborts["command_specifier"] = a::command_specifier;
    aborts["out_of_memory"] = a::out_of_memory;
    aborts["unsupported_access"] = a::unsupported_access;
    aborts["write_only"] = a::write_only;
    aborts["read_only"] = a::read_only;
    aborts["no_object"] = a::no_object;
    aborts["cannot_map"] = a::cannot_map;
    aborts["pdo_length"] = a::pdo_length;
    aborts["parameter_incompatibility"] = a::parameter_incompatibility;
    aborts["internal_incompatibility"] = a::internal_incompatibility;
    aborts["hardware_error"] = a::hardware_error;
    aborts["length_mismatch"] = a::length_mismatch;
    aborts["length_too_high"] = a::length_too_high;
    aborts["length_too_low"] = a::length_too_low;
    aborts["no_sub_index"] = a::no_sub_index;
    aborts["value_range"] = a::value_range;
    aborts["value_too_high"] = a::value_too_high;
    aborts["value_too_low"] = a::value_too_low;
    aborts["max_below_min"] = a::max_below_min;
    aborts["resource_unavailable"] = a::resource_unavailable;
    aborts["general"] = a::general;
    aborts["cannot_store"] = a::cannot_store;
    aborts["local_control"] = a::local_control;
    aborts["device_state"] = a::device_state;
    aborts["no_dictionary"] = a::no_dictionary;
    aborts["no_data"] = a::no_data;
    m.attr("SDO_ABORT") = aborts;
  }

  // --- frames ---------------------------------------------------------------------------------------
  py::class_<co::CanFrame>(
      m, "CanFrame",
      "One classical CAN data frame with an 11-bit id (immutable). Equal when id and data are.")
      .def(py::init(&make_frame), py::arg("id"), py::arg("data") = py::bytes(),
           "A frame from its id (0..0x7FF) and up to 8 data bytes (bytes, bytearray or ints 0..255).")
      .def_property_readonly(
          "id", [](const co::CanFrame& f) { return f.id; }, "11-bit identifier.")
      .def_property_readonly(
          "dlc", [](const co::CanFrame& f) { return f.dlc; }, "Number of data bytes, 0..8.")
      .def_property_readonly("data", &data_of, "The data bytes (dlc of them).")
      .def(
          "__eq__", [](const co::CanFrame& a, const co::CanFrame& b) { return a == b; }, py::is_operator())
      .def(
          "__ne__", [](const co::CanFrame& a, const co::CanFrame& b) { return a != b; }, py::is_operator())
      .def("__hash__", [](const co::CanFrame& f) { return py::hash(py::make_tuple(f.id, data_of(f))); })
      .def("__repr__", &frame_repr)
      .def("__str__", [](const co::CanFrame& f) { return std::string(co::format_candump(f).view()); })
      .def(py::pickle([](const co::CanFrame& f) { return py::make_tuple(f.id, data_of(f)); },
                      [](const py::tuple& t) {
                        if (t.size() != 2) throw py::value_error("CanFrame state: expected (id, data)");
                        return make_frame(t[0].cast<long long>(), t[1]);
                      }));

  py::class_<co::CobId>(m, "CobId", "A COB id taken apart: the function and the node (0 for NMT and SYNC).")
      .def_readonly("function", &co::CobId::function)
      .def_readonly("node", &co::CobId::node)
      .def("__repr__", [](const co::CobId& c) {
        return std::string("CobId(") + co::cob_function_name(c.function) + ", node " +
               std::to_string(c.node) + ")";
      });
  m.def(
      "classify", [](long long id) { return co::classify(checked<std::uint32_t>("id", id, 0, u32_max)); },
      py::arg("id"), "What a received id is: function (id >> 7) and node (the low 7 bits).");
  m.def("cob_function_name", &co::cob_function_name, py::arg("function"),
        "Short name of a COB function: 'NMT', 'SYNC', 'EMCY', 'TPDO1', 'SDO tx', 'heartbeat', ...");

  // --- candump text -----------------------------------------------------------------------------------
  m.def(
      "format_candump",
      [](const co::CanFrame& f, const std::string& interface) {
        return std::string(co::format_candump(f, interface).view());
      },
      py::arg("frame"), py::arg("interface") = "can0",
      "candump's screen layout: 'can0  601   [8]  2F 60 60 00 01 00 00 00'.");
  m.def(
      "format_candump_log",
      [](const co::CanFrame& f, std::int64_t time_ns, const std::string& interface) {
        return std::string(co::format_candump_log(f, time_ns, interface).view());
      },
      py::arg("frame"), py::arg("time_ns"), py::arg("interface") = "can0",
      "candump's log layout (candump -l, canplayer): '(1436509052.249713) can0 601#2F60600001000000'.\n"
      "The time is printed in microseconds (truncated from ns).");

  py::class_<ParsedLine>(m, "ParsedFrame",
                         "The outcome of parse_candump: a frame and its time, or the error and its column.")
      .def_property_readonly("ok", [](const ParsedLine& p) { return static_cast<bool>(p.parsed); })
      .def("__bool__", [](const ParsedLine& p) { return static_cast<bool>(p.parsed); })
      .def_property_readonly(
          "error", [](const ParsedLine& p) { return p.parsed.error; },
          "ParseError.none when the line was a frame.")
      .def_property_readonly(
          "message", [](const ParsedLine& p) { return std::string(p.parsed.message()); },
          "The error in words.")
      .def_property_readonly(
          "column", [](const ParsedLine& p) { return p.parsed.column; },
          "0-based offset into the line where the error was found.")
      .def_property_readonly(
          "frame", [](const ParsedLine& p) { return p.parsed ? py::cast(p.parsed.frame) : py::none(); },
          "The frame, or None on error.")
      .def_property_readonly(
          "time_ns",
          [](const ParsedLine& p) {
            return p.parsed && p.parsed.has_time ? py::cast(p.parsed.time_ns) : py::none();
          },
          "From the '(seconds.fraction)' prefix, ns; None when the line has none.")
      .def_readonly("interface", &ParsedLine::interface, "Interface name ('can0'); empty on early errors.")
      .def("__repr__", [](const ParsedLine& p) {
        if (!p.parsed)
          return "ParsedFrame(error at column " + std::to_string(p.parsed.column) + ": " +
                 p.parsed.message() + ")";
        return "ParsedFrame(" + p.interface + " " + frame_repr(p.parsed.frame) +
               (p.parsed.has_time ? " at " + std::to_string(p.parsed.time_ns) + " ns" : std::string()) + ")";
      });
  m.def(
      "parse_candump",
      [](const std::string& line) {
        ParsedLine out{co::parse_candump(line), {}};
        out.interface = std::string(out.parsed.interface);  // the view points into `line`
        out.parsed.interface = {};
        return out;
      },
      py::arg("line"),
      "Parses one candump line, in the log layout '(t) can0 601#2F60...' or the screen layout\n"
      "'can0  601   [8]  2F 60 ...', each with or without a leading '(t)'. Never raises: see .ok,\n"
      ".error, .message and .column.");

  // --- codecs ---------------------------------------------------------------------------------------
  m.def(
      "nmt_frame",
      [](co::NmtCommand command, long long node) {
        return co::nmt_frame(command, checked<std::uint8_t>("node", node, 0, co::max_node_id));
      },
      py::arg("command"), py::arg("node") = 0,
      "NMT command to `node` (0 = every node): id 0x000, [command, node].");
  m.def(
      "sync_frame", []() { return co::make_frame(co::cob::sync, {}); }, "SYNC: id 0x080, no data.");
  m.def(
      "heartbeat_frame",
      [](long long node, co::NmtState state) { return co::heartbeat_frame(node_of(node), state); },
      py::arg("node"), py::arg("state"),
      "Heartbeat (boot-up with NmtState.boot_up): id 0x700 + node, [state].");
  m.def(
      "emcy_frame",
      [](long long node, long long code, long long reg, const py::object& manufacturer) {
        const std::vector<std::uint8_t> bytes = bytes_of("manufacturer", manufacturer);
        if (bytes.size() > 5)
          throw py::value_error("manufacturer: expected at most 5 bytes, got " +
                                std::to_string(bytes.size()));
        std::array<std::uint8_t, 5> extra{};
        for (std::size_t i = 0; i < bytes.size(); ++i) extra[i] = bytes[i];
        return co::emcy_frame(node_of(node), u16_of("error_code", code), u8_of("error_register", reg), extra);
      },
      py::arg("node"), py::arg("error_code"), py::arg("error_register"),
      py::arg("manufacturer") = py::bytes(),
      "EMCY: id 0x080 + node, [code LE, error register, 5 manufacturer bytes].");
  m.def(
      "sdo_download_request",
      [](long long node, long long index, long long sub, long long value, long long size) {
        const auto bytes = checked<std::size_t>("size", size, 1, 4);
        const long long lo = -(1LL << (8 * bytes - 1)), hi = (1LL << (8 * bytes)) - 1;
        const auto raw = static_cast<std::uint32_t>(checked<long long>("value", value, lo, hi));
        return co::sdo_download_request(node_of(node), u16_of("index", index), u8_of("sub", sub), raw, bytes);
      },
      py::arg("node"), py::arg("index"), py::arg("sub"), py::arg("value"), py::arg("size"),
      "Expedited SDO download of `value` (size 1..4 bytes; negative values in two's complement) to\n"
      "index:sub of `node`: id 0x600 + node, command 0x2F/0x2B/0x27/0x23.");
  m.def(
      "sdo_upload_request",
      [](long long node, long long index, long long sub) {
        return co::sdo_upload_request(node_of(node), u16_of("index", index), u8_of("sub", sub));
      },
      py::arg("node"), py::arg("index"), py::arg("sub"),
      "SDO upload request: id 0x600 + node, command 0x40.");
  m.def(
      "sdo_abort_frame",
      [](long long cob_id, long long index, long long sub, long long code) {
        return co::sdo_abort_frame(checked<std::uint32_t>("cob_id", cob_id, 0, co::max_standard_id),
                                   u16_of("index", index), u8_of("sub", sub), u32_of("code", code));
      },
      py::arg("cob_id"), py::arg("index"), py::arg("sub"), py::arg("code"),
      "SDO abort on channel `cob_id` (0x600 + node from a client, 0x580 + node from a server).");
  m.def(
      "sdo_download_response",
      [](long long node, long long index, long long sub) {
        return co::sdo_download_response(node_of(node), u16_of("index", index), u8_of("sub", sub));
      },
      py::arg("node"), py::arg("index"), py::arg("sub"),
      "A server's download confirmation: id 0x580 + node, 0x60.");
  m.def(
      "sdo_upload_response",
      [](long long node, long long index, long long sub, long long value, long long size) {
        const auto bytes = checked<std::size_t>("size", size, 1, 4);
        return co::sdo_upload_response(
            node_of(node), u16_of("index", index), u8_of("sub", sub),
            static_cast<std::uint32_t>(
                checked<long long>("value", value, -(1LL << (8 * bytes - 1)), (1LL << (8 * bytes)) - 1)),
            bytes);
      },
      py::arg("node"), py::arg("index"), py::arg("sub"), py::arg("value"), py::arg("size"),
      "A server's expedited upload answer: id 0x580 + node, command 0x4F/0x4B/0x47/0x43.");
  m.def(
      "rpdo1_frame",
      [](long long node, long long control, long long target) {
        return co::rpdo1_frame(node_of(node), u16_of("controlword", control),
                               i32_of("target_position", target));
      },
      py::arg("node"), py::arg("controlword"), py::arg("target_position"),
      "RPDO1 of this project: id 0x200 + node, [controlword LE16, target position LE32].");
  m.def(
      "tpdo1_frame",
      [](long long node, long long status, long long position) {
        return co::tpdo1_frame(node_of(node), u16_of("statusword", status),
                               i32_of("position_actual", position));
      },
      py::arg("node"), py::arg("statusword"), py::arg("position_actual"),
      "TPDO1 of this project: id 0x180 + node, [statusword LE16, position actual LE32].");

  py::class_<co::NmtMessage>(m, "NmtMessage", "A decoded NMT command.")
      .def_readonly("command", &co::NmtMessage::command)
      .def_readonly("node", &co::NmtMessage::node, "0 = every node.")
      .def("addresses", &co::NmtMessage::addresses, py::arg("node"), "Whether node `node` must obey it.")
      .def("__repr__", [](const co::NmtMessage& n) {
        return std::string("NmtMessage(") + co::nmt_command_name(n.command) + ", node " +
               std::to_string(n.node) + ")";
      });
  py::class_<co::Heartbeat>(m, "Heartbeat", "A decoded heartbeat (or boot-up).")
      .def_readonly("node", &co::Heartbeat::node)
      .def_readonly("state", &co::Heartbeat::state)
      .def("__repr__", [](const co::Heartbeat& h) {
        return "Heartbeat(node " + std::to_string(h.node) + ", " + co::nmt_state_name(h.state) + ")";
      });
  py::class_<co::Emcy>(m, "Emcy", "A decoded emergency message.")
      .def_readonly("node", &co::Emcy::node)
      .def_readonly("error_code", &co::Emcy::error_code)
      .def_readonly("error_register", &co::Emcy::error_register)
      .def_property_readonly("manufacturer",
                             [](const co::Emcy& e) {
                               return py::bytes(reinterpret_cast<const char*>(e.manufacturer.data()), 5);
                             })
      .def_property_readonly("is_error_reset", &co::Emcy::is_error_reset, "Code 0x0000: the errors cleared.")
      .def_property_readonly(
          "message", [](const co::Emcy& e) { return std::string(e.message()); }, "The error code in words.")
      .def("__repr__", [](const co::Emcy& e) {
        return "Emcy(node " + std::to_string(e.node) + ", " + hex(e.error_code, 4) + " " + e.message() +
               ", register " + hex(e.error_register, 2) + ")";
      });
  py::class_<co::DriveFeedback>(m, "DriveFeedback", "A decoded TPDO1: statusword and position actual.")
      .def_readonly("node", &co::DriveFeedback::node)
      .def_readonly("statusword", &co::DriveFeedback::statusword)
      .def_readonly("position_actual", &co::DriveFeedback::position_actual, "counts")
      .def_property_readonly("state", &co::DriveFeedback::state)
      .def("__repr__", [](const co::DriveFeedback& f) {
        return "DriveFeedback(node " + std::to_string(f.node) + ", " + hex(f.statusword, 4) + " " +
               co::drive_state_name(f.state()) + ", position " + std::to_string(f.position_actual) + ")";
      });
  py::class_<co::DriveSetPoint>(m, "DriveSetPoint", "A decoded RPDO1: controlword and target position.")
      .def_readonly("node", &co::DriveSetPoint::node)
      .def_readonly("controlword", &co::DriveSetPoint::controlword)
      .def_readonly("target_position", &co::DriveSetPoint::target_position, "counts")
      .def("__repr__", [](const co::DriveSetPoint& s) {
        return "DriveSetPoint(node " + std::to_string(s.node) + ", " + hex(s.controlword, 4) + ", target " +
               std::to_string(s.target_position) + ")";
      });

  py::enum_<co::SdoRequest::Kind>(m, "SdoRequestKind", "What an SDO request is, as a server sees it.")
      .value("download", co::SdoRequest::Kind::download, "expedited initiate download")
      .value("upload", co::SdoRequest::Kind::upload, "initiate upload")
      .value("abort", co::SdoRequest::Kind::abort)
      .value("unsupported", co::SdoRequest::Kind::unsupported, "segmented, block, unknown, or not 8 bytes");
  py::class_<co::SdoRequest>(m, "SdoRequest", "A decoded SDO request (client -> server).")
      .def_readonly("kind", &co::SdoRequest::kind)
      .def_readonly("index", &co::SdoRequest::index)
      .def_readonly("sub", &co::SdoRequest::sub)
      .def_readonly("value", &co::SdoRequest::value, "Raw unsigned value (downloads).")
      .def_readonly("size", &co::SdoRequest::size, "1..4, or 0 when not indicated.")
      .def_readonly("abort_code", &co::SdoRequest::abort_code)
      .def("__repr__", [](const co::SdoRequest& r) {
        return "SdoRequest(" + std::to_string(static_cast<int>(r.kind)) + ", " + hex(r.index, 4) + ":" +
               std::to_string(r.sub) + ", value " + hex(r.value, 8) + ")";
      });
  py::enum_<co::SdoResponse::Kind>(m, "SdoResponseKind", "What an SDO answer is, as a client sees it.")
      .value("download_done", co::SdoResponse::Kind::download_done)
      .value("upload_expedited", co::SdoResponse::Kind::upload_expedited)
      .value("upload_segmented", co::SdoResponse::Kind::upload_segmented)
      .value("abort", co::SdoResponse::Kind::abort)
      .value("invalid", co::SdoResponse::Kind::invalid);
  py::class_<co::SdoResponse>(m, "SdoResponse", "A decoded SDO answer (server -> client).")
      .def_readonly("kind", &co::SdoResponse::kind)
      .def_readonly("index", &co::SdoResponse::index)
      .def_readonly("sub", &co::SdoResponse::sub)
      .def_readonly("value", &co::SdoResponse::value, "Raw unsigned value (uploads).")
      .def_readonly("size", &co::SdoResponse::size)
      .def_readonly("abort_code", &co::SdoResponse::abort_code)
      .def("__repr__", [](const co::SdoResponse& r) {
        return "SdoResponse(" + std::to_string(static_cast<int>(r.kind)) + ", " + hex(r.index, 4) + ":" +
               std::to_string(r.sub) + ", value " + hex(r.value, 8) + ", abort " + hex(r.abort_code, 8) + ")";
      });

  m.def(
      "decode_nmt", [](const co::CanFrame& f) { return decoded<co::NmtMessage>(f, co::decode_nmt); },
      py::arg("frame"), "NmtMessage, or None unless a well-formed NMT command.");
  m.def(
      "decode_heartbeat",
      [](const co::CanFrame& f) { return decoded<co::Heartbeat>(f, co::decode_heartbeat); }, py::arg("frame"),
      "Heartbeat, or None unless a heartbeat of a valid node with a known state.");
  m.def(
      "decode_emcy", [](const co::CanFrame& f) { return decoded<co::Emcy>(f, co::decode_emcy); },
      py::arg("frame"), "Emcy, or None unless an 8-byte EMCY of a valid node.");
  m.def(
      "decode_tpdo1", [](const co::CanFrame& f) { return decoded<co::DriveFeedback>(f, co::decode_tpdo1); },
      py::arg("frame"), "DriveFeedback, or None unless a TPDO1 with the 6 mapped bytes.");
  m.def(
      "decode_rpdo1", [](const co::CanFrame& f) { return decoded<co::DriveSetPoint>(f, co::decode_rpdo1); },
      py::arg("frame"), "DriveSetPoint, or None unless an RPDO1 with the 6 mapped bytes.");
  m.def("decode_sdo_request", &co::decode_sdo_request, py::arg("frame"),
        "The SDO request in a frame's data (kind unsupported when it is none).");
  m.def("decode_sdo_response", &co::decode_sdo_response, py::arg("frame"),
        "The SDO answer in a frame's data (kind invalid when it is none).");

  // --- words ------------------------------------------------------------------------------------------
  m.def(
      "sdo_abort_message",
      [](long long code) { return std::string(co::sdo_abort_message(u32_of("code", code))); },
      py::arg("code"), "An SDO abort code in words (CiA 301).");
  m.def(
      "emcy_code_message",
      [](long long code) { return std::string(co::emcy_code_message(u16_of("code", code))); },
      py::arg("code"), "An EMCY error code in words: the exact code when well known, else its class.");
  m.def(
      "error_register_bits", [](long long code) { return co::error_register_bits(u16_of("code", code)); },
      py::arg("code"), "The error register (0x1001) bits an error of this code sets.");
  m.def("drive_state_name", &co::drive_state_name, py::arg("state"), "'operation enabled', 'fault', ...");
  m.def("nmt_state_name", &co::nmt_state_name, py::arg("state"), "'operational', 'pre-operational', ...");
  m.def("nmt_command_name", &co::nmt_command_name, py::arg("command"), "'start remote node', ...");
  m.def(
      "decode_statusword", [](long long word) { return co::decode_statusword(u16_of("statusword", word)); },
      py::arg("statusword"), "The CiA 402 state a statusword codes (DriveState.unknown for none).");
  m.def(
      "controlword_towards_operation_enabled",
      [](co::DriveState state, long long previous) {
        return optional_u16(co::controlword_towards_operation_enabled(state, u16_of("previous", previous)));
      },
      py::arg("state"), py::arg("previous"),
      "The host's next controlword on the way to operation enabled (0x06 -> 0x07 -> 0x0F; from fault 0x00\n"
      "then 0x80), or None while the drive is in a state it leaves by itself.");

  // --- the drive simulator ----------------------------------------------------------------------------
  bind_config(m);

  py::class_<co::DriveCounters>(m, "DriveCounters", "What a simulated drive has seen and sent.")
      .def_readonly("frames_accepted", &co::DriveCounters::frames_accepted)
      .def_readonly("frames_dropped", &co::DriveCounters::frames_dropped)
      .def_readonly("frames_pushed_back", &co::DriveCounters::frames_pushed_back)
      .def_readonly("malformed_frames", &co::DriveCounters::malformed_frames)
      .def_readonly("sdo_requests", &co::DriveCounters::sdo_requests)
      .def_readonly("sdo_aborts", &co::DriveCounters::sdo_aborts, "Aborts this drive sent.")
      .def_readonly("syncs", &co::DriveCounters::syncs)
      .def_readonly("rpdos", &co::DriveCounters::rpdos)
      .def_readonly("emcys", &co::DriveCounters::emcys)
      .def_readonly("heartbeats", &co::DriveCounters::heartbeats)
      .def_readonly("boot_ups", &co::DriveCounters::boot_ups)
      .def_readonly("outbox_overflows", &co::DriveCounters::outbox_overflows,
                    "Frames lost: nobody collected.")
      .def("__repr__", [](const co::DriveCounters& c) {
        return "DriveCounters(accepted " + std::to_string(c.frames_accepted) + ", sdo " +
               std::to_string(c.sdo_requests) + ", rpdos " + std::to_string(c.rpdos) + ", syncs " +
               std::to_string(c.syncs) + ", emcys " + std::to_string(c.emcys) + ")";
      });

  py::class_<co::DriveSimulator>(
      m, "DriveSimulator",
      "A CiA 402 servo drive on CANopen, simulated without I/O: frames and time in (receive, tick), frames\n"
      "out (collect). Boots into pre-operational with a boot-up message on the first tick. Calls must come\n"
      "with non-decreasing times (an earlier time counts as the latest one seen).")
      .def(py::init<const co::DriveConfig&>(), py::arg_v("config", co::DriveConfig{}, "DriveConfig()"))
      .def("receive", &co::DriveSimulator::receive, py::arg("frame"), py::arg("now_ns"),
           "One frame from the bus; advances the drive to `now_ns` first, as tick would.")
      .def("tick", &co::DriveSimulator::tick, py::arg("now_ns"),
           "Lets time pass: boot-up on the first call, motion, fault reaction, heartbeats.")
      .def(
          "collect", [](co::DriveSimulator& d, std::int64_t now_ns) { return collect_all(d, now_ns); },
          py::arg("now_ns"), "The frames due by `now_ns`, oldest first (they leave the outbox).")
      .def_property_readonly("pending_frames", &co::DriveSimulator::pending_frames,
                             "Frames waiting, due or not.")
      .def_property_readonly("node_id", &co::DriveSimulator::node_id)
      .def_property_readonly("config", &co::DriveSimulator::config, "The configuration (a copy).")
      .def_property_readonly("booted", &co::DriveSimulator::booted)
      .def_property_readonly("nmt_state", &co::DriveSimulator::nmt_state)
      .def_property_readonly("drive_state", &co::DriveSimulator::drive_state)
      .def_property_readonly("statusword", &co::DriveSimulator::statusword,
                             "0x6041 as the drive reports it now.")
      .def_property_readonly("controlword", &co::DriveSimulator::controlword, "0x6040 last received.")
      .def_property_readonly("mode_of_operation_display", &co::DriveSimulator::mode_of_operation_display)
      .def_property_readonly("position_actual", &co::DriveSimulator::position_actual, "0x6064, counts.")
      .def_property_readonly("demand_position", &co::DriveSimulator::demand_position,
                             "The trajectory's position before any injected lag, counts.")
      .def_property_readonly("demand_velocity", &co::DriveSimulator::demand_velocity, "counts/s")
      .def_property_readonly("moving", &co::DriveSimulator::moving)
      .def_property_readonly("active_target", &co::DriveSimulator::active_target,
                             "The target of the move being run (or last run), counts.")
      .def_property_readonly("move_end_ns", &co::DriveSimulator::move_end_ns, "When the running move ends.")
      .def_property_readonly("target_position_object", &co::DriveSimulator::target_position_object, "0x607A.")
      .def_property_readonly("error_register", &co::DriveSimulator::error_register, "0x1001.")
      .def_property_readonly("heartbeat_producer_ms", &co::DriveSimulator::heartbeat_producer_ms, "0x1017.")
      .def_property_readonly("counters", &co::DriveSimulator::counters, "DriveCounters (a copy).")
      // fault injection
      .def(
          "drop_next_frames",
          [](co::DriveSimulator& d, long long count) { d.drop_next_frames(u32_of("count", count)); },
          py::arg("count"), "The next `count` frames meant for this drive are lost on the way.")
      .def(
          "delay_responses",
          [](co::DriveSimulator& d, std::int64_t delay_ns) { d.delay_responses(delay_ns); },
          py::arg("delay_ns"),
          "Answers (SDO, TPDO, PDO-length EMCY) leave `delay_ns` after their request; 0 ends it.")
      .def("stop_heartbeat", &co::DriveSimulator::stop_heartbeat, py::arg("stopped") = true,
           "The heartbeat producer falls silent (True) or resumes (False).")
      .def(
          "raise_fault",
          [](co::DriveSimulator& d, std::int64_t now_ns, long long code) {
            d.raise_fault(now_ns, u16_of("error_code", code));
          },
          py::arg("now_ns"), py::arg("error_code") = co::emcy_code::generic,
          "A drive fault: EMCY `error_code` now, fault reaction active, then fault.")
      .def(
          "raise_following_error",
          [](co::DriveSimulator& d, long long lag) { d.raise_following_error(i32_of("lag_counts", lag)); },
          py::arg("lag_counts"),
          "The actual position trails the demand by `lag_counts`; beyond 0x6065 while enabled: statusword\n"
          "bit 13 and EMCY 0x8611. 0 removes the lag.")
      .def(
          "abort_next_sdo",
          [](co::DriveSimulator& d, long long code) { d.abort_next_sdo(u32_of("abort_code", code)); },
          py::arg("abort_code"), "The next SDO request is answered with this abort and not executed.")
      .def("reboot", &co::DriveSimulator::reboot, py::arg("now_ns"),
           "Power cycle: boot-up, pre-operational, switch on disabled, the dictionary back to the config.")
      .def(
          "push_back_next_frames",
          [](co::DriveSimulator& d, long long count) { d.push_back_next_frames(u32_of("count", count)); },
          py::arg("count"),
          "The next `count` frames addressed to this drive alone are refused with tx_queue_full (ENOBUFS).")
      .def("__repr__", [](const co::DriveSimulator& d) {
        return "DriveSimulator(node " + std::to_string(d.node_id()) + ", " +
               co::nmt_state_name(d.nmt_state()) + ", " + co::drive_state_name(d.drive_state()) +
               ", position " + std::to_string(d.position_actual()) + ")";
      });

  py::class_<co::DriveNetwork>(
      m, "DriveNetwork",
      "Simulated drives on one simulated bus: every frame the host sends reaches every drive; the drives'\n"
      "frames come back drive by drive, in the order they were configured. Drives do not hear one another.")
      .def(py::init<const std::vector<co::DriveConfig>&>(), py::arg("configs"),
           "One drive per configuration; ValueError for an invalid or repeated node id.")
      .def_static(
          "consecutive",
          [](long long first, long long count, const co::DriveConfig& base) {
            const auto n = checked<std::size_t>("count", count, 1, co::max_node_id);
            const auto f = checked<std::uint8_t>("first_node", first, 1,
                                                 co::max_node_id + 1 - static_cast<long long>(n));
            return co::DriveNetwork::consecutive(f, n, base);
          },
          py::arg("first_node"), py::arg("count"), py::arg_v("base", co::DriveConfig{}, "DriveConfig()"),
          "`count` drives with node ids first_node, first_node + 1, ..., all else as in `base`.")
      .def("__len__", &co::DriveNetwork::size)
      .def("__getitem__", &drive_at, py::arg("index"), py::return_value_policy::reference_internal,
           "The drive at `index` (configuration order; negative counts from the end).")
      .def(
          "find",
          [](co::DriveNetwork& net, long long node) -> co::DriveSimulator* {
            return net.find(node_of(node));
          },
          py::arg("node"), py::return_value_policy::reference_internal,
          "The drive with this node id, or None.")
      .def_property_readonly(
          "node_ids",
          [](const co::DriveNetwork& net) {
            std::vector<int> ids;
            for (std::size_t i = 0; i < net.size(); ++i) ids.push_back(net[i].node_id());
            return ids;
          },
          "Node ids in configuration order.")
      .def("send", &co::DriveNetwork::send, py::arg("frame"), py::arg("now_ns"),
           "Puts a host frame on the bus; TxStatus.queue_full when push-back is injected (then nobody got "
           "it).")
      .def("tick", &co::DriveNetwork::tick, py::arg("now_ns"), "Lets time pass on every drive.")
      .def(
          "collect", [](co::DriveNetwork& net, std::int64_t now_ns) { return collect_all(net, now_ns); },
          py::arg("now_ns"), "Every frame due by `now_ns` from every drive, drive by drive.")
      .def(
          "push_back_next_sends",
          [](co::DriveNetwork& net, long long count) { net.push_back_next_sends(u32_of("count", count)); },
          py::arg("count"), "The next `count` sends fail with TxStatus.queue_full, whatever they carry.")
      .def_property_readonly("frames_sent", &co::DriveNetwork::frames_sent,
                             "Host frames that reached the bus.")
      .def("__repr__", [](const co::DriveNetwork& net) {
        return "DriveNetwork(" + std::to_string(net.size()) + " drives)";
      });

  bind_controller(m);
}

}  // namespace serpentine::python
