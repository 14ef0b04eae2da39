// serpentine._core.canopen, part: the CiA 402 drive simulator, its configuration and fault injection,
// and the simulated network of drives (docs/design.md §10.2).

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

#include "bind_canopen_common.hpp"

namespace serpentine::python::canopen_binding {

// --- DriveConfig: one checked property per field -------------------------------------------------

template <typename T>
void config_field(py::class_<co::DriveConfig>& cls, const char* name, T co::DriveConfig::*field, long long lo,
                  long long hi, const char* doc) {
  cls.def_property(
      name, [field](const co::DriveConfig& c) { return c.*field; },
      [field, name, lo, hi](co::DriveConfig& c, long long v) { c.*field = checked<T>(name, v, lo, hi); },
      doc);
}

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

void bind_simulator(py::module_& m) {
  bind_config(m);

  py::class_<co::DriveCounters>(m, "DriveCounters", "What a simulated drive has seen and sent.")
      .def_readonly("frames_dropped", &co::DriveCounters::frames_dropped)
      .def_readonly("sdo_requests", &co::DriveCounters::sdo_requests)
      .def_readonly("sdo_aborts", &co::DriveCounters::sdo_aborts, "Aborts this drive sent.")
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
      .def_property_readonly("node_id", &co::DriveSimulator::node_id)
      .def_property_readonly("config", &co::DriveSimulator::config, "The configuration (a copy).")
      .def_property_readonly("nmt_state", &co::DriveSimulator::nmt_state)
      .def_property_readonly("drive_state", &co::DriveSimulator::drive_state)
      .def_property_readonly("statusword", &co::DriveSimulator::statusword,
                             "0x6041 as the drive reports it now.")
      .def_property_readonly("controlword", &co::DriveSimulator::controlword, "0x6040 last received.")
      .def_property_readonly("mode_of_operation_display", &co::DriveSimulator::mode_of_operation_display)
      .def_property_readonly("position_actual", &co::DriveSimulator::position_actual, "0x6064, counts.")
      .def_property_readonly("moving", &co::DriveSimulator::moving)
      .def_property_readonly("active_target", &co::DriveSimulator::active_target,
                             "The target of the move being run (or last run), counts.")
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
}

}  // namespace serpentine::python::canopen_binding
