// The C++ model, built by serpentine.Manipulator (which validates the user's input first).

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "arrays.hpp"
#include "serpentine/manipulator.hpp"

namespace serpentine::python {

void bind_manipulator(py::module_& m) {
  m.attr("MAX_SECTIONS") = max_sections;
  m.attr("LARGEST_NODE_ID") = largest_node_id;
  m.attr("MAX_COUNTS_PER_REV") = static_cast<std::int64_t>(max_counts_per_rev);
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
  py::class_<Manipulator>(m, "Model", "Immutable manipulator model of the C++ core (lengths mm, angles rad).")
      .def(py::init([](const Eigen::VectorXd& lengths, const Angles& angle_limits, double total_bend_limit,
                       double cable_radius, double disc_offset, const Eigen::VectorXd& cable_phase,
                       double rail_stroke, double base_height, double cable_lead, double feed_lead,
                       double counts_per_rev, const Eigen::VectorXi& axis_direction,
                       const Eigen::VectorXi& node_id) {
             Manipulator model;
             model.lengths = lengths;
             model.angle_limits = angle_limits;
             model.total_bend_limit = total_bend_limit;
             model.cable_radius = cable_radius;
             model.disc_offset = disc_offset;
             model.cable_phase = cable_phase;
             model.rail_stroke = rail_stroke;
             model.base_height = base_height;
             model.cable_lead = cable_lead;
             model.feed_lead = feed_lead;
             model.counts_per_rev = counts_per_rev;
             model.axis_direction = axis_direction;
             model.node_id = node_id;
             const std::string error = validation_error(model);
             if (!error.empty()) throw py::value_error("manipulator: " + error);
             return model;
           }),
           py::arg("lengths"), py::arg("angle_limits"), py::arg("total_bend_limit"), py::arg("cable_radius"),
           py::arg("disc_offset"), py::arg("cable_phase"), py::arg("rail_stroke"), py::arg("base_height"),
           py::arg("cable_lead"), py::arg("feed_lead"), py::arg("counts_per_rev"), py::arg("axis_direction"),
           py::arg("node_id"), "Build and validate a model; raises ValueError naming the field at fault.")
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
      .def_readonly("node_id", &Manipulator::node_id);
}

}  // namespace serpentine::python
