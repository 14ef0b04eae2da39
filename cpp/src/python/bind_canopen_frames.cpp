// serpentine._core.canopen, part: CAN frames, COB ids and candump text (docs/design.md §5).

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

void bind_frames(py::module_& m) {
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
}

}  // namespace serpentine::python::canopen_binding
