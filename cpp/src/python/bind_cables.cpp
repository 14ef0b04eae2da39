// Cable model and drive scaling bindings.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "serpentine/cables.hpp"
#include "serpentine/drive_scaling.hpp"

namespace serpentine::python {

void bind_cables(py::module_& m) {
  m.def(
      "cable_displacements",
      [](const Manipulator& model, const Array& angles) {
        const int n = model.sections();
        require_shape("angles", angles, {-1, n, 2});
        const py::ssize_t batch = angles.shape(0);
        Array dl = new_array({batch, n, 3});
        for (py::ssize_t t = 0; t < batch; ++t) {
          Eigen::Map<const Angles> in(angles.data() + t * n * 2, n, 2);
          Eigen::Map<CableMatrix> out(dl.mutable_data() + t * n * 3, n, 3);
          cable_displacements(model, in, out);
        }
        return dl;
      },
      py::arg("model"), py::arg("angles"), "Cable length changes (T, N, 3) mm of angles (T, N, 2).");

  m.def(
      "cable_jacobian",
      [](const Manipulator& model, const Array& angles) {
        const int n = model.sections();
        require_shape("angles", angles, {n, 2});
        Eigen::MatrixXd jac(3 * n, 2 * n);
        cable_jacobian(model, Eigen::Map<const Angles>(angles.data(), n, 2), jac);
        return jac;
      },
      py::arg("model"), py::arg("angles"), "d(cable displacements)/d(angles), (3N, 2N).");

  m.def(
      "cable_angles",
      [](const Manipulator& model, const Array& dl, double tolerance, int max_iterations) {
        const int n = model.sections();
        require_shape("displacements", dl, {n, 3});
        Angles angles(n, 2);
        const CableInverseResult r = cable_angles(model, Eigen::Map<const CableMatrix>(dl.data(), n, 3),
                                                  angles, tolerance, max_iterations);
        return py::make_tuple(angles, r.converged, r.section, r.residual, r.iterations);
      },
      py::arg("model"), py::arg("displacements"), py::arg("tolerance") = 1e-12,
      py::arg("max_iterations") = 100,
      "Cable inverse: (N, 3) displacements -> (angles (N, 2), converged, failed section, residual mm, "
      "iterations).");

  m.def(
      "axis_counts",
      [](const Manipulator& model, const Array& dl, double base) {
        const int n = model.sections();
        require_shape("displacements", dl, {n, 3});
        Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1> counts(model.axes());
        const Eigen::Map<const CableMatrix> d(dl.data(), n, 3);
        const int unheld = axis_counts(model, d, base, counts);
        if (unheld >= 0)
          throw py::value_error(drive_position_error(
              model, unheld,
              unheld == model.feed_axis() ? base
                                          : d(unheld / cables_per_section, unheld % cables_per_section)));
        return counts;
      },
      py::arg("model"), py::arg("displacements"), py::arg("base"),
      "Absolute targets in counts of every axis: 3N cables, then the feed. Raises ValueError naming the\n"
      "axis whose count is outside the drive's 32-bit range.");

  m.def(
      "counts_per_mm",
      [](const Manipulator& model, int axis) {
        if (axis < 0 || axis >= model.axes())
          throw py::value_error("axis: expected 0.." + std::to_string(model.axes() - 1) + ", got " +
                                std::to_string(axis));
        return counts_per_mm(model, axis);
      },
      py::arg("model"), py::arg("axis"), "Signed counts per mm of axis `axis`.");
}

}  // namespace serpentine::python
