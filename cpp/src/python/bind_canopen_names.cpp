// serpentine._core.canopen, part: the enums and constants of CANopen (COB functions, NMT, CiA 402 states,
// candump parse errors, simulator answers) and the object, statusword and SDO abort tables
// (docs/design.md §5). Registered first: later signatures name these types.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <list>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bind_canopen_common.hpp"

namespace serpentine::python::canopen_binding {

namespace {

// A dict of named constants (objects, statusword bits, abort codes) for Python.
py::dict name_table(std::initializer_list<std::pair<const char*, std::uint32_t>> entries) {
  py::dict table;
  for (const auto& [name, value] : entries) table[name] = value;
  return table;
}

}  // namespace

void bind_names(py::module_& m) {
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

  // --- constants: name -> value, as Python reads them (OBJECT["statusword"] == 0x6041) -----------
  namespace o = co::object;
  namespace s = co::statusword;
  namespace a = co::sdo_abort;
  m.attr("OBJECT") = name_table({
      {"device_type", o::device_type},
      {"error_register", o::error_register},
      {"consumer_heartbeat_time", o::consumer_heartbeat_time},
      {"producer_heartbeat_time", o::producer_heartbeat_time},
      {"controlword", o::controlword},
      {"statusword", o::statusword},
      {"modes_of_operation", o::modes_of_operation},
      {"modes_of_operation_display", o::modes_of_operation_display},
      {"position_actual", o::position_actual},
      {"following_error_window", o::following_error_window},
      {"target_position", o::target_position},
      {"software_position_limit", o::software_position_limit},
      {"max_profile_velocity", o::max_profile_velocity},
      {"profile_velocity", o::profile_velocity},
      {"profile_acceleration", o::profile_acceleration},
      {"profile_deceleration", o::profile_deceleration},
  });
  m.attr("STATUSWORD") = name_table({
      {"ready_to_switch_on", s::ready_to_switch_on},
      {"switched_on", s::switched_on},
      {"operation_enabled", s::operation_enabled},
      {"fault", s::fault},
      {"voltage_enabled", s::voltage_enabled},
      {"quick_stop", s::quick_stop},
      {"switch_on_disabled", s::switch_on_disabled},
      {"warning", s::warning},
      {"remote", s::remote},
      {"target_reached", s::target_reached},
      {"internal_limit_active", s::internal_limit_active},
      {"set_point_acknowledge", s::set_point_acknowledge},
      {"following_error", s::following_error},
  });
  m.attr("SDO_ABORT") = name_table({
      {"toggle_bit", a::toggle_bit},
      {"timeout", a::timeout},
      {"command_specifier", a::command_specifier},
      {"out_of_memory", a::out_of_memory},
      {"unsupported_access", a::unsupported_access},
      {"write_only", a::write_only},
      {"read_only", a::read_only},
      {"no_object", a::no_object},
      {"cannot_map", a::cannot_map},
      {"pdo_length", a::pdo_length},
      {"parameter_incompatibility", a::parameter_incompatibility},
      {"internal_incompatibility", a::internal_incompatibility},
      {"hardware_error", a::hardware_error},
      {"length_mismatch", a::length_mismatch},
      {"length_too_high", a::length_too_high},
      {"length_too_low", a::length_too_low},
      {"no_sub_index", a::no_sub_index},
      {"value_range", a::value_range},
      {"value_too_high", a::value_too_high},
      {"value_too_low", a::value_too_low},
      {"max_below_min", a::max_below_min},
      {"resource_unavailable", a::resource_unavailable},
      {"general", a::general},
      {"cannot_store", a::cannot_store},
      {"local_control", a::local_control},
      {"device_state", a::device_state},
      {"no_dictionary", a::no_dictionary},
      {"no_data", a::no_data},
  });
}

}  // namespace serpentine::python::canopen_binding
