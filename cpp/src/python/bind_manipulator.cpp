// The C++ manipulator description: serpentine.Manipulator is a view of a Model built here, by the
// one set of rules (manipulator_description.hpp) and the one TOML loader and writer
// (manipulator_toml.hpp).

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "arrays.hpp"
#include "serpentine/manipulator_toml.hpp"

namespace serpentine::python {

namespace {

// A Python value as the description sees it: bool, int (any size), float, str, and lists,
// tuples and arrays of those (numpy scalars included); anything else is `other`.
DescriptionValue value_of(py::handle h) {
  static const py::handle numpy_bool = py::object(py::module_::import("numpy").attr("bool_")).release();
  static const py::handle numpy_integer = py::object(py::module_::import("numpy").attr("integer")).release();
  static const py::handle numpy_floating =
      py::object(py::module_::import("numpy").attr("floating")).release();
  static const py::handle numpy_array = py::object(py::module_::import("numpy").attr("ndarray")).release();
  DescriptionValue v;
  PyObject* o = h.ptr();
  if (PyBool_Check(o) || py::isinstance(h, numpy_bool)) {
    v.kind = DescriptionValue::boolean;
    v.whole = PyObject_IsTrue(o);
  } else if (PyLong_Check(o) || py::isinstance(h, numpy_integer)) {
    const py::int_ number = py::reinterpret_steal<py::int_>(PyNumber_Index(o));
    int overflow = 0;
    const long long whole = PyLong_AsLongLongAndOverflow(number.ptr(), &overflow);
    if (overflow) {
      v.kind = DescriptionValue::huge;
      v.text = py::str(number.attr("__repr__")());
    } else {
      v.kind = DescriptionValue::integer;
      v.whole = whole;
      v.number = static_cast<double>(whole);
    }
  } else if (PyFloat_Check(o) || py::isinstance(h, numpy_floating)) {
    v.kind = DescriptionValue::real;
    v.number = py::cast<double>(h);
  } else if (PyUnicode_Check(o)) {
    v.kind = DescriptionValue::string;
    v.text = py::cast<std::string>(h);
  } else if (PyList_Check(o) || PyTuple_Check(o) || py::isinstance(h, numpy_array)) {
    const py::object items = py::isinstance(h, numpy_array) ? h.attr("ravel")().attr("tolist")()
                                                            : py::reinterpret_borrow<py::object>(h);
    v.kind = DescriptionValue::array;
    for (const py::handle item : items) v.items.push_back(value_of(item));
  } else {
    v.kind = DescriptionValue::other;
    v.text = py::repr(h);
  }
  return v;
}

py::object error_tuple(const DescriptionError& e) { return py::make_tuple(e.field, e.value, e.allowed); }

// (model, None) or (None, (field, value, allowed)).
py::tuple result(const Manipulator& model, const DescriptionError& e) {
  if (!e.ok()) return py::make_tuple(py::none(), error_tuple(e));
  return py::make_tuple(model, py::none());
}

}  // namespace

void bind_manipulator(py::module_& m) {
  m.attr("MAX_SECTIONS") = max_sections;
  m.attr("LARGEST_NODE_ID") = largest_node_id;
  m.attr("MAX_COUNTS_PER_REV") = static_cast<std::int64_t>(max_counts_per_rev);
  m.attr("ENCODER_COUNTS") = encoder_counts;
  m.def(
      "encoder_entry",
      [](const std::string& text, int sections) -> py::object {
        int joint = 0, axis = 0;
        if (!parse_encoder_entry(text, sections, joint, axis)) return py::none();
        return py::make_tuple(joint, axis == 0 ? "yaw" : "pitch");
      },
      py::arg("text"), py::arg("sections"),
      "(joint, 'yaw' | 'pitch') of an encoder order entry \"J.yaw\" / \"J.pitch\" (J in 1..sections, digits\n"
      "only), or None: the rule of the description file and of the plan file.");
  m.def(
      "description_keys",
      [] {
        py::list out;
        for (int k = 0; k < description_key_count; ++k) {
          const DescriptionKey& d = description_keys[k];
          out.append(py::make_tuple(d.keyword, d.table, d.key, d.scale, description_key_notes[k]));
        }
        return out;
      },
      "Every key of the description, in file order: (keyword, table, key, file-to-API factor, comment).");
  m.def(
      "build_model",
      [](const py::dict& keywords) {
        std::vector<DescriptionValue> storage(description_key_count);
        DescriptionValues values{};
        for (const auto& [name, value] : keywords) {
          const int k = description_keyword_index(py::cast<std::string>(name));
          if (k < 0) throw py::type_error("unexpected keyword argument " + std::string(py::repr(name)));
          if (value.is_none()) continue;  // the default
          storage[static_cast<std::size_t>(k)] = value_of(value);
          values[static_cast<std::size_t>(k)] = &storage[static_cast<std::size_t>(k)];
        }
        Manipulator model;
        const DescriptionError e = build_manipulator(values, DescriptionUnits::api, model);
        return result(model, e);
      },
      py::arg("keywords"),
      "A model from the constructor's keywords (API units; None or absent: the default):\n"
      "(model, None) or (None, (field, value, allowed)).");
  m.def(
      "build_model_file",
      [](const py::dict& tables, const std::string& source) {
        std::vector<DescriptionValue> storage(description_key_count);
        DescriptionValues values{};
        for (const auto& [name, table] : tables) {
          const std::string table_name = py::str(name);
          if (!PyDict_Check(table.ptr()) || !is_description_table(table_name))
            return result({},
                          unknown_table_error(source, table_name,
                                              PyDict_Check(table.ptr()) ? "'...'" : shown(value_of(table))));
          for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(table)) {
            const std::string key_name = py::str(key);
            const int k = description_file_key_index(table_name, key_name);
            if (k < 0)
              return result({}, unknown_key_error(source, table_name, key_name, shown(value_of(value))));
            storage[static_cast<std::size_t>(k)] = value_of(value);
            values[static_cast<std::size_t>(k)] = &storage[static_cast<std::size_t>(k)];
          }
        }
        Manipulator model;
        DescriptionError e = build_manipulator(values, DescriptionUnits::file, model);
        if (!e.ok()) e.field = source + ": " + e.field;
        return result(model, e);
      },
      py::arg("tables"), py::arg("source"),
      "A model from the nested dictionary of a description file (file units), as read_model_file.");
  m.def(
      "read_model_toml",
      [](const std::string& text, const std::string& source) {
        Manipulator model;
        const DescriptionError e = read_manipulator_toml(text, source, model);
        return result(model, e);
      },
      py::arg("text"), py::arg("source"), "A model from a description file's text, as read_model_file.");
  m.def(
      "read_model_file",
      [](const std::string& path) {
        Manipulator model;
        const DescriptionError e = read_manipulator_file(path, model);
        return result(model, e);
      },
      py::arg("path"), "A model from a description file: (model, None) or (None, (field, value, allowed)).");
  m.def(
      "model_entries",
      [](const Manipulator& model) {
        py::list out;
        for (const auto& [k, text] : description_entries(model))
          out.append(
              py::make_tuple(std::string(description_keys[k].table) + "." + description_keys[k].key, text));
        return out;
      },
      py::arg("model"), "(\"<table>.<key>\", TOML value text) of every key as the file writes it.");
  m.def("model_toml", &write_manipulator_toml, py::arg("model"),
        "The commented description file of the model (what `serpentine init` writes).");
  py::class_<Manipulator>(m, "Model", "Immutable manipulator model of the C++ core (lengths mm, angles rad).")
      .def_static("prototype", &Manipulator::prototype, "The paper's 6 x 185 mm arm.")
      .def_property_readonly("sections", &Manipulator::sections)
      .def_property_readonly("axes", &Manipulator::axes)
      .def_readonly("lengths", &Manipulator::lengths)
      .def_readonly("angle_limits", &Manipulator::angle_limits)
      .def_readonly("total_bend_limit", &Manipulator::total_bend_limit)
      .def_readonly("cable_radius", &Manipulator::cable_radius)
      .def_readonly("disc_offset", &Manipulator::disc_offset)
      .def_readonly("cable_phase", &Manipulator::cable_phase)
      .def_readonly("rail_stroke", &Manipulator::rail_stroke)
      .def_readonly("base_height", &Manipulator::base_height)
      .def_readonly("cable_lead", &Manipulator::cable_lead)
      .def_readonly("feed_lead", &Manipulator::feed_lead)
      .def_readonly("counts_per_rev", &Manipulator::counts_per_rev)
      .def_readonly("axis_direction", &Manipulator::axis_direction)
      .def_readonly("node_id", &Manipulator::node_id)
      .def_property_readonly(
          "speeds",
          [](const Manipulator& model) {
            const DriveSpeeds& s = model.speeds;
            return py::make_tuple(s.cable_max_velocity, s.cable_max_acceleration, s.feed_max_velocity,
                                  s.feed_max_acceleration);
          },
          "(cable_max_velocity, cable_max_acceleration, feed_max_velocity, feed_max_acceleration), mm/s and "
          "mm/s^2")
      .def_property_readonly(
          "encoder_joint",
          [](const Manipulator& model) -> const Eigen::VectorXi& { return model.encoders.joint; },
          py::return_value_policy::reference_internal, "joint 1..N of every encoder of the chain")
      .def_property_readonly(
          "encoder_axis",
          [](const Manipulator& model) -> const Eigen::VectorXi& { return model.encoders.axis; },
          py::return_value_policy::reference_internal, "axis (0 yaw, 1 pitch) of every encoder of the chain")
      .def_property_readonly(
          "encoder_zero",
          [](const Manipulator& model) -> const Eigen::VectorXi& { return model.encoders.zero; },
          py::return_value_policy::reference_internal, "raw reading of every encoder at zero angle")
      .def_property_readonly(
          "encoder_period", [](const Manipulator& model) { return model.encoders.period; }, "s")
      .def_property_readonly(
          "spi_frequency", [](const Manipulator& model) { return model.encoders.spi_frequency; }, "Hz");
}

}  // namespace serpentine::python
