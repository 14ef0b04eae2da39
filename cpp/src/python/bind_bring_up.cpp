// The bring-up's view of a drive in serpentine._core.canopen (docs/design.md §9): PDO layouts, the
// objects of a drive (from an EDS through parse_eds, or from entries another reader found, e.g.
// the `canopen` package's import_od), drive setups and the notes of a bring-up in words.

#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/drive_pdos.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/pdo_config.hpp"

namespace py = pybind11;

namespace serpentine::python {

namespace co = serpentine::canopen;

namespace {

co::ObjectAccessType access_of(const std::string& text) {
  if (text == "ro") return co::ObjectAccessType::read_only;
  if (text == "wo") return co::ObjectAccessType::write_only;
  if (text == "rw" || text == "rwr" || text == "rww") return co::ObjectAccessType::read_write;
  if (text == "const") return co::ObjectAccessType::constant;
  throw py::value_error("access: expected ro, wo, rw, rwr, rww or const, got '" + text + "'");
}

const char* access_name(co::ObjectAccessType access) {
  switch (access) {
    case co::ObjectAccessType::read_only:
      return "ro";
    case co::ObjectAccessType::write_only:
      return "wo";
    case co::ObjectAccessType::read_write:
      return "rw";
    case co::ObjectAccessType::constant:
      return "const";
  }
  return "?";
}

std::uint8_t small(const char* name, long long v, long long lo, long long hi) {
  if (v < lo || v > hi)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(lo) + ".." + std::to_string(hi) +
                          ", got " + std::to_string(v));
  return static_cast<std::uint8_t>(v);
}

}  // namespace

void bind_bring_up(py::module_& m) {
  py::class_<co::PdoLayout>(m, "PdoLayout",
                            "Which RPDO / TPDO of a drive the controller uses and how they are sent "
                            "(pdo_config.hpp).")
      .def(py::init([](long long rpdo, long long tpdo, long long rpdo_transmission,
                       long long tpdo_transmission, bool disable_other_tpdos) {
             co::PdoLayout p;
             p.rpdo = small("rpdo", rpdo, 1, 4);
             p.tpdo = small("tpdo", tpdo, 1, 4);
             p.rpdo_transmission = small("rpdo_transmission", rpdo_transmission, 0, 255);
             p.tpdo_transmission = small("tpdo_transmission", tpdo_transmission, 0, 255);
             p.disable_other_tpdos = disable_other_tpdos;
             const std::string error = p.validation_error();
             if (!error.empty()) throw py::value_error("PdoLayout: " + error);
             return p;
           }),
           py::kw_only(), py::arg("rpdo") = 1, py::arg("tpdo") = 1, py::arg("rpdo_transmission") = 255,
           py::arg("tpdo_transmission") = 1, py::arg("disable_other_tpdos") = true)
      .def_readonly("rpdo", &co::PdoLayout::rpdo)
      .def_readonly("tpdo", &co::PdoLayout::tpdo)
      .def_readonly("rpdo_transmission", &co::PdoLayout::rpdo_transmission)
      .def_readonly("tpdo_transmission", &co::PdoLayout::tpdo_transmission)
      .def_readonly("disable_other_tpdos", &co::PdoLayout::disable_other_tpdos)
      .def("__repr__", [](const co::PdoLayout& p) {
        return "PdoLayout(rpdo=" + std::to_string(p.rpdo) + ", tpdo=" + std::to_string(p.tpdo) +
               ", rpdo_transmission=" + std::to_string(p.rpdo_transmission) +
               ", tpdo_transmission=" + std::to_string(p.tpdo_transmission) + ")";
      });

  py::class_<co::DriveObjects>(m, "DriveObjects",
                               "The objects of a drive as its EDS / DCF lists them; DriveObjects() knows "
                               "nothing (the bring-up probes by SDO).")
      .def(py::init<>())
      .def_static(
          "from_entries",
          [](const std::vector<std::tuple<int, int, std::string>>& entries, const std::string& source) {
            co::DriveObjects objects;
            objects.known = true;
            objects.source = source;
            for (const auto& [index, sub, access] : entries)
              objects.entries.push_back(
                  {static_cast<std::uint16_t>(small("index", index >> 8, 0, 0xFF) << 8 | (index & 0xFF)),
                   small("sub", sub, 0, 0xFF), access_of(access)});
            std::sort(objects.entries.begin(), objects.entries.end(),
                      [](const co::DictionaryEntry& a, const co::DictionaryEntry& b) {
                        return a.index < b.index || (a.index == b.index && a.sub < b.sub);
                      });
            return objects;
          },
          py::arg("entries"), py::arg("source"),
          "From (index, sub, access) triples, access one of ro, wo, rw, rwr, rww, const.")
      .def_readonly("known", &co::DriveObjects::known)
      .def_readonly("source", &co::DriveObjects::source)
      .def("has", &co::DriveObjects::has, py::arg("index"), py::arg("sub"),
           "Whether the drive has it (always True when nothing is known).")
      .def(
          "entries",
          [](const co::DriveObjects& o) {
            std::vector<std::tuple<int, int, std::string>> out;
            for (const co::DictionaryEntry& e : o.entries)
              out.emplace_back(e.index, e.sub, access_name(e.access));
            return out;
          },
          "(index, sub, access) of every object, sorted.")
      .def("__len__", [](const co::DriveObjects& o) { return o.entries.size(); })
      .def("__repr__", [](const co::DriveObjects& o) {
        return o.known ? "DriveObjects(" + o.source + ", " + std::to_string(o.entries.size()) + " entries)"
                       : std::string("DriveObjects(unknown)");
      });
  m.def(
      "parse_eds",
      [](const std::string& text, const std::string& source) {
        try {
          return co::parse_eds(text, source);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
      },
      py::arg("text"), py::arg("source") = "EDS",
      "The objects of an EDS / DCF text (the C++ reader serpentine-can uses); ValueError naming the line.");

  py::class_<co::DriveSetup>(m, "DriveSetup", "One drive as the bring-up sees it: node, PDO layout, objects.")
      .def(py::init([](long long node, const co::PdoLayout& pdo, const co::DriveObjects& objects) {
             co::DriveSetup d;
             d.node = small("node", node, 1, 127);
             d.pdo = pdo;
             d.objects = objects;
             return d;
           }),
           py::arg("node"), py::arg_v("pdo", co::PdoLayout{}, "PdoLayout()"),
           py::arg_v("objects", co::DriveObjects{}, "DriveObjects()"))
      .def_readonly("node", &co::DriveSetup::node)
      .def_readonly("pdo", &co::DriveSetup::pdo)
      .def_readonly("objects", &co::DriveSetup::objects)
      .def("__repr__", [](const co::DriveSetup& d) {
        return "DriveSetup(node=" + std::to_string(d.node) + ", " +
               (d.objects.known ? d.objects.source : std::string("probed")) + ")";
      });

  py::enum_<co::PdoMap>(m, "PdoMap", "The PDOs a simulated drive starts with.")
      .value("factory", co::PdoMap::factory)
      .value("serpentine", co::PdoMap::serpentine);
}

}  // namespace serpentine::python
