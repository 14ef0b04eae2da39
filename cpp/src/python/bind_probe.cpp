// The bus prober in serpentine._core.canopen (probe.hpp): what `serpentine drives` and
// `serpentine-can probe` both run, so that the two faces ask the same objects and judge a drive
// by the same rules. serpentine.can.drives.probe_drives puts it on a python-can bus.

#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "serpentine/canopen/probe.hpp"

namespace py = pybind11;

namespace serpentine::python {

namespace co = serpentine::canopen;

namespace {

const char* result_name(co::ObjectRead::Result r) {
  switch (r) {
    case co::ObjectRead::Result::value:
      return "value";
    case co::ObjectRead::Result::absent:
      return "absent";
    case co::ObjectRead::Result::aborted:
      return "aborted";
    case co::ObjectRead::Result::no_answer:
      return "no answer";
    case co::ObjectRead::Result::error:
      return "error";
  }
  return "?";
}

co::ProbeConfig probe_config(const std::vector<int>& nodes, long long sdo_timeout_ns) {
  co::ProbeConfig c;
  for (const int n : nodes) {
    if (!co::valid_node_id(static_cast<unsigned>(n)))
      throw py::value_error("nodes: expected node ids 1..127, got " + std::to_string(n));
    c.nodes.push_back(static_cast<std::uint8_t>(n));
  }
  c.sdo_timeout_ns = sdo_timeout_ns;
  return c;
}

}  // namespace

void bind_probe(py::module_& parent) {
  py::module_ m = parent.attr("canopen").cast<py::module_>();

  m.def(
      "parse_node_list",
      [](const std::string& text) {
        std::vector<std::uint8_t> nodes;
        std::string error;
        if (!co::parse_node_list(text, nodes, error)) throw py::value_error(error);
        return std::vector<int>(nodes.begin(), nodes.end());
      },
      py::arg("text"), "'1-19,25' -> [1, ..., 19, 25]; ValueError naming the item for anything else.");

  py::enum_<co::ProbeVerdict>(m, "ProbeVerdict", "What a probe made of a node.")
      .value("absent", co::ProbeVerdict::absent, "no answer to 0x1000 within the SDO timeout")
      .value("ready", co::ProbeVerdict::ready,
             "a CiA 402 drive with profile position and every object needed")
      .value("unfit", co::ProbeVerdict::unfit, "answered, but serpentine cannot run it: see reasons()");

  py::class_<co::NodeProbe>(m, "NodeProbe", "Everything one node answered to a probe, in the order asked.")
      .def_readonly("node", &co::NodeProbe::node)
      .def_property_readonly("verdict", &co::NodeProbe::verdict)
      .def("reasons", &co::NodeProbe::reasons,
           "Why serpentine cannot run the drive, one line each (empty: it can).")
      .def(
          "value",
          [](const co::NodeProbe& p, int index, int sub) -> std::optional<std::uint32_t> {
            std::uint32_t v = 0;
            if (index < 0 || index > 0xFFFF || sub < 0 || sub > 0xFF) return std::nullopt;
            if (!p.value(static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub), v))
              return std::nullopt;
            return v;
          },
          py::arg("index"), py::arg("sub") = 0,
          "The value index:sub answered, or None (absent, aborted, no answer, or not asked).")
      .def(
          "reads",
          [](const co::NodeProbe& p) {
            std::vector<std::tuple<int, int, std::string, std::uint32_t, std::uint32_t>> out;
            for (const co::ObjectRead& r : p.reads)
              out.emplace_back(r.index, r.sub, result_name(r.result), r.value, r.abort_code);
            return out;
          },
          "[(index, sub, result, value, abort_code)] in the order asked; result is 'value', 'absent', "
          "'aborted', 'no answer' or 'error'.")
      .def(
          "pdo",
          [](const co::NodeProbe& p, bool receive, int number) {
            if (number < 1 || number > 4)
              throw py::value_error("number: expected 1..4, got " + std::to_string(number));
            const co::ProbedPdo d = p.pdo(receive, static_cast<std::uint8_t>(number));
            py::dict out;
            out["present"] = d.present;
            out["cob_id"] = d.cob_id;
            out["enabled"] = d.enabled();
            out["transmission"] = d.transmission_known ? py::cast(d.transmission) : py::none();
            std::vector<std::tuple<int, int, int>> entries;
            for (std::uint8_t k = 0; k < d.count; ++k)
              entries.emplace_back(d.entries[k] >> 16, (d.entries[k] >> 8) & 0xFF, d.entries[k] & 0xFF);
            out["mapping"] = entries;
            return out;
          },
          py::arg("receive"), py::arg("number"),
          "RPDO (receive=True) or TPDO `number` as the node has it: {present, cob_id, enabled, transmission, "
          "mapping: [(index, sub, bits)]}.")
      .def(
          "layout",
          [](const co::NodeProbe& p) {
            bool fits = false;
            const co::PdoLayout l = p.layout(fits);
            return py::make_tuple(l.rpdo, l.tpdo, fits);
          },
          "(rpdo, tpdo, fits): the PDO numbers the bring-up would take with the drive's EDS, and whether "
          "their maps hold its two objects.")
      .def(
          "describe",
          [](const co::NodeProbe& p, long long sdo_timeout_ns) {
            return co::describe_probe(p, sdo_timeout_ns);
          },
          py::arg("sdo_timeout_ns") = co::SdoClient::default_timeout_ns,
          "The node as a table (what serpentine-can probe prints).");

  py::class_<co::Prober>(
      m, "Prober",
      "The sans-IO bus prober: every node asked at once, one SDO upload outstanding per node. "
      "start, then receive every frame, tick with the time, and send tx_front / tx_pop while "
      "tx_pending; done when tick returns True.")
      .def(py::init([](const std::vector<int>& nodes, long long sdo_timeout_ns) {
             try {
               return co::Prober(probe_config(nodes, sdo_timeout_ns));
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("nodes") = std::vector<int>{},
           py::arg("sdo_timeout_ns") = co::SdoClient::default_timeout_ns,
           "Probe `nodes` (empty: 1..127); a node that does not answer 0x1000 within `sdo_timeout_ns` is "
           "absent.")
      .def("start", &co::Prober::start, py::arg("now_ns"))
      .def("receive", &co::Prober::receive, py::arg("frame"), py::arg("now_ns"),
           "Offer a received frame (anything; only SDO answers of probed nodes are taken).")
      .def("tick", &co::Prober::tick, py::arg("now_ns"), "Declare timeouts; True once every node is done.")
      .def("tx_pending", &co::Prober::tx_pending)
      .def("tx_front", &co::Prober::tx_front, "The next frame to send.")
      .def("tx_pop", &co::Prober::tx_pop, py::arg("now_ns"),
           "The front frame was sent at `now_ns` (its timeout counts from here).")
      .def_property_readonly("done", &co::Prober::done)
      .def_property_readonly("sdo_timeout_ns", &co::Prober::sdo_timeout_ns)
      .def_property_readonly("frames_sent", &co::Prober::frames_sent)
      .def_property_readonly("nodes", &co::Prober::nodes, "A NodeProbe per node asked, in the order asked.")
      .def(
          "node",
          [](const co::Prober& p, int id) -> const co::NodeProbe& {
            const co::NodeProbe* n = id >= 0 && id <= 127 ? p.node(static_cast<std::uint8_t>(id)) : nullptr;
            if (!n) throw py::key_error("node " + std::to_string(id) + " was not probed");
            return *n;
          },
          py::arg("id"), py::return_value_policy::reference_internal)
      .def("describe_scan", &co::describe_scan, "One line: nodes, time, ready / unfit / absent.");
}

}  // namespace serpentine::python
