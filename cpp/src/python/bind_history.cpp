// serpentine._core.history: the run history of serpentine-can (cpp/src/can/history.hpp), bound
// so that Python writes and reads it through the same code as the executable: the same flock,
// WAL and synchronous=FULL, quick_check, schema, rows and dry-run marking. serpentine.can.history
// wraps it (numpy rows, HistoryError).

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "history.hpp"

namespace serpentine::python {

namespace py = pybind11;

namespace {

using can::History;
using IntArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using IntsArray = py::array_t<int, py::array::c_style | py::array::forcecast>;
using RealArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A failure of the history (the message says which file and why); Python's HistoryError.
struct HistoryFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void check(bool ok, const History& h, const std::string& error) {
  if (!ok) throw HistoryFailure(error.empty() ? "history '" + h.path() + "': " + h.last_error() : error);
}

void require_size(const char* name, py::ssize_t got, py::ssize_t expected) {
  if (got != expected)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(expected) + " values, got " +
                          std::to_string(got));
}

}  // namespace

void bind_history(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "history", "The run history of serpentine-can (SQLite), as the executable writes and reads it.");
  py::register_exception<HistoryFailure>(m, "HistoryFailure", PyExc_RuntimeError);
  m.attr("SCHEMA") = can::history_schema_name;
  m.attr("SCHEMA_VERSION") = can::history_schema_version;

  py::class_<History>(m, "History")
      .def(py::init([](const std::string& path, bool create) {
             std::string error;
             std::unique_ptr<History> h = History::open(path, error, create);
             if (!h) throw HistoryFailure(error);
             return h;
           }),
           py::arg("path"), py::arg("create") = true,
           "Opens (with `create`, creating) the history under an exclusive flock, checks it "
           "(quick_check, schema), sets WAL and synchronous=FULL.")
      .def_property_readonly("path", &History::path)
      .def("meta", &History::meta, py::arg("key"), "The meta value, '' when absent.")
      .def("dry_run", &History::dry_run)
      .def("pragma", [](History& h, const std::string& name) { return h.pragma(name.c_str()); })
      .def("steps",
           [](History& h) {
             std::vector<int> out;
             std::string error;
             check(h.steps(out, error), h, error.empty() ? "" : "history '" + h.path() + "': " + error);
             return out;
           })
      .def(
          "rows",
          [](History& h) {
            std::vector<can::HistoryRow> rows;
            std::string error;
            check(h.rows(rows, error), h, error.empty() ? "" : "history '" + h.path() + "': " + error);
            py::list out;
            for (const can::HistoryRow& r : rows)
              out.append(py::make_tuple(r.step, r.base_mm, IntArray(r.targets.size(), r.targets.data())));
            return out;
          },
          "(step, base_mm, targets) of every recorded step, ascending.")
      .def(
          "events",
          [](History& h) {
            std::vector<can::HistoryEvent> events;
            std::string error;
            check(h.events(events, error), h, error.empty() ? "" : "history '" + h.path() + "': " + error);
            py::list out;
            for (const can::HistoryEvent& e : events)
              out.append(py::make_tuple(e.time_unix_s, e.kind,
                                        e.step < 0 ? py::object(py::none()) : py::int_(e.step), e.detail));
            return out;
          },
          "(time_unix_s, kind, step or None, detail) of every event, in order.")
      .def(
          "begin_run",
          [](History& h, const std::string& plan_path, const std::string& plan_text, int plan_steps,
             int sections, const std::vector<int>& node_ids, bool keep_start, bool dry_run,
             const std::string& session, const std::string& reach) {
            std::string error;
            check(h.begin_run({plan_path, plan_text, plan_steps, sections, node_ids, session, reach},
                              keep_start, dry_run, error),
                  h, error);
          },
          py::arg("plan_path"), py::arg("plan_text"), py::arg("plan_steps"), py::arg("sections"),
          py::arg("node_ids"), py::arg("keep_start") = false, py::arg("dry_run") = false,
          py::arg("session") = "", py::arg("reach") = "",
          "Writes the meta rows of a run (plan_sha256 of plan_text's UTF-8 bytes) and deletes the step "
          "rows (with keep_start, all but step 0). session 'teleop' and reach (meta teleop_reach, counts "
          "per axis) mark a manual session's history, whose rows are the planner's history entries.")
      .def(
          "insert_step",
          [](History& h, int step, double time_unix_s, double elapsed_s, double duration_s, double base_mm,
             const IntsArray& node_ids, const IntArray& target, const IntArray& velocity,
             const IntArray& acceleration, const RealArray& angles) {
            const py::ssize_t axes = node_ids.size();
            require_size("target", target.size(), axes);
            require_size("velocity", velocity.size(), axes);
            require_size("acceleration", acceleration.size(), axes);
            if (angles.size() % 2) throw py::value_error("angles: expected alpha, theta pairs");
            const can::HistoryStep row{step,
                                       duration_s,
                                       base_mm,
                                       static_cast<int>(axes),
                                       static_cast<int>(angles.size() / 2),
                                       node_ids.data(),
                                       target.data(),
                                       velocity.data(),
                                       acceleration.data(),
                                       angles.data()};
            bool ok;
            {
              py::gil_scoped_release release;  // the commit waits for the disk (synchronous=FULL)
              ok = h.insert_step(row, time_unix_s, elapsed_s);
            }
            check(ok, h, "");
          },
          py::arg("step"), py::arg("time_unix_s"), py::arg("elapsed_s"), py::arg("duration_s"),
          py::arg("base_mm"), py::arg("node_ids"), py::arg("target"), py::arg("velocity"),
          py::arg("acceleration"), py::arg("angles"),
          "Writes one step's rows in one transaction (replacing a row of that step), durable on return.")
      .def(
          "delete_step",
          [](History& h, int step) {
            bool ok;
            {
              py::gil_scoped_release release;
              ok = h.delete_step(step);
            }
            check(ok, h, "");
          },
          py::arg("step"))
      .def(
          "log_event",
          [](History& h, const std::string& kind, int step, const std::string& detail) {
            check(h.log_event(kind.c_str(), step, detail), h, "");
          },
          py::arg("kind"), py::arg("step"), py::arg("detail"), "An informational event (step -1: none).");
}

}  // namespace serpentine::python
