// serpentine._core.canopen, part: the CiA 301 / CiA 402 codecs (NMT, SYNC, heartbeat, EMCY, PDOs, SDO)
// and the words for their codes (docs/design.md §5).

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

void bind_codecs(py::module_& m) {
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
}

}  // namespace serpentine::python::canopen_binding
