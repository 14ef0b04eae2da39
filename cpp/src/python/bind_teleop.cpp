// Manual navigation: the operator command, the input log, the gamepad decoders' map and the online
// executor (cpp/include/serpentine/teleop). Python's serpentine.teleop wraps them.

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "arrays.hpp"
#include "bind_planner.hpp"
#include "serpentine/teleop/gamepad.hpp"
#include "serpentine/teleop/input_log.hpp"
#include "serpentine/teleop/replay.hpp"

namespace serpentine::python {

namespace py = pybind11;
using namespace serpentine::teleop;

namespace {

DriveLimits limits_of(const Manipulator& m, const py::dict& d) {
  const auto counts = [&](const char* key) {
    const auto a = d[key].cast<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>();
    if (a.ndim() != 1 || a.shape(0) != m.axes())
      throw py::value_error(std::string("limits[") + key + "]: expected " + std::to_string(m.axes()) +
                            " values");
    return Counts(Eigen::Map<const Counts>(a.data(), a.shape(0)));
  };
  DriveLimits l{counts("max_velocity"), counts("max_acceleration"), counts("min_position"),
                counts("max_position"), d["end_tolerance"].cast<double>()};
  const std::string error = serpentine::validation_error(m, l);
  if (!error.empty()) throw py::value_error("drive limits: " + error);
  return l;
}

}  // namespace

void bind_teleop(py::module_& m) {
  // InputLogError(message, line, key): a ValueError that keeps where the log went wrong.
  static const py::handle input_log_error =
      py::exception<InputLogError>(m, "InputLogError", PyExc_ValueError).release();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputLogError& e) {
      PyErr_SetObject(input_log_error.ptr(), py::make_tuple(e.what(), e.line(), e.key()).ptr());
    }
  });

  py::class_<Command>(m, "Command", "One sample of the operator's input (docs/design.md §14).")
      .def(py::init([](double t, double yaw, double pitch, double feed, bool enable, bool quick_stop,
                       bool aim) { return Command{t, yaw, pitch, feed, enable, quick_stop, aim}; }),
           py::kw_only(), py::arg("t") = 0.0, py::arg("yaw") = 0.0, py::arg("pitch") = 0.0,
           py::arg("feed") = 0.0, py::arg("enable") = false, py::arg("quick_stop") = false,
           py::arg("aim") = false)
      .def_readwrite("t", &Command::t)
      .def_readwrite("yaw", &Command::yaw)
      .def_readwrite("pitch", &Command::pitch)
      .def_readwrite("feed", &Command::feed)
      .def_readwrite("enable", &Command::enable)
      .def_readwrite("quick_stop", &Command::quick_stop)
      .def_readwrite("aim", &Command::aim)
      .def("__copy__", [](const Command& c) { return c; })
      .def("__repr__", [](const Command& c) { return "Command(" + input_log_line(c) + ")"; });

  m.def("input_log_line", &input_log_line, py::arg("command"), "One input-log line (no newline).");
  m.def(
      "read_input_log_text",
      [](const std::string& text, const std::string& source) {
        std::istringstream in(text);
        return read_input_log(in, source);
      },
      py::arg("text"), py::arg("source") = "input log",
      "Every command of an input log's text; raises InputLogError(message, line, key).");
  m.def("read_input_log_file", &read_input_log_file, py::arg("path"), "Every command of an input-log file.");

  py::class_<InputLogReader>(m, "InputLogReader", "Reads an input log line by line (a pipe as lines come).")
      .def(py::init<std::string>(), py::arg("source") = "input log")
      .def(
          "read_line", [](InputLogReader& r, const std::string& line) { return r.read_line(line); },
          py::arg("line"))
      .def_property_readonly("line", &InputLogReader::line);

  py::class_<AxisBinding>(m, "AxisBinding")
      .def(py::init<>())
      .def_readwrite("code", &AxisBinding::code)
      .def_readwrite("invert", &AxisBinding::invert)
      .def_readwrite("minimum", &AxisBinding::minimum)
      .def_readwrite("maximum", &AxisBinding::maximum);
  py::class_<GamepadMap>(m, "GamepadMap", "Which axes and buttons make the command, and the dead zone.")
      .def(py::init<>())
      .def_static("xbox_js", &GamepadMap::xbox_js)
      .def_static("xbox_evdev", &GamepadMap::xbox_evdev)
      .def_readwrite("yaw", &GamepadMap::yaw)
      .def_readwrite("pitch", &GamepadMap::pitch)
      .def_readwrite("feed", &GamepadMap::feed)
      .def_readwrite("enable", &GamepadMap::enable)
      .def_readwrite("quick_stop", &GamepadMap::quick_stop)
      .def_readwrite("aim", &GamepadMap::aim)
      .def_readwrite("dead_zone", &GamepadMap::dead_zone);
  py::class_<GamepadState>(m, "GamepadState", "A gamepad's state from the kernel's event records.")
      .def(py::init<GamepadMap>(), py::arg("map"))
      .def(
          "apply_js_bytes",
          [](GamepadState& s, const py::bytes& b) {
            const std::string data = b;
            return s.apply_js_bytes(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
          },
          py::arg("data"), "Applies whole js_event records (8 bytes); returns the bytes used.")
      .def(
          "apply_evdev_bytes",
          [](GamepadState& s, const py::bytes& b) {
            const std::string data = b;
            return s.apply_evdev_bytes(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
          },
          py::arg("data"), "Applies whole input_event records (24 bytes); returns the bytes used.")
      .def("command", &GamepadState::command, py::arg("t"));

  py::class_<Rates>(m, "TeleopRates", "Rates at full deflection and the control period.")
      .def(py::init([](double period, double tip_speed, double turn_rate, double aim_rate) {
             return Rates{period, tip_speed, turn_rate, aim_rate};
           }),
           py::kw_only(), py::arg("period") = Rates{}.period, py::arg("tip_speed") = Rates{}.tip_speed,
           py::arg("turn_rate") = Rates{}.turn_rate, py::arg("aim_rate") = Rates{}.aim_rate)
      .def_readwrite("period", &Rates::period)
      .def_readwrite("tip_speed", &Rates::tip_speed)
      .def_readwrite("turn_rate", &Rates::turn_rate)
      .def_readwrite("aim_rate", &Rates::aim_rate);
  m.def("teleop_steer_angle", &steer_angle, py::arg("model"), py::arg("rates"),
        "The steering angle at full deflection, rad.");

  py::class_<PeriodResult>(m, "PeriodResult", "The outcome of one control period.")
      .def_readonly("time", &PeriodResult::time)
      .def_property_readonly("motion", [](const PeriodResult& r) { return motion_name(r.motion); })
      .def_property_readonly("event", [](const PeriodResult& r) { return event_name(r.event); })
      .def_property_readonly("why",
                             [](const PeriodResult& r) {
                               switch (r.why) {
                                 case Refusal::planner:
                                   return "planner";
                                 case Refusal::position_limit:
                                   return "position_limit";
                                 case Refusal::axis_speed:
                                   return "axis_speed";
                                 default:
                                   return "";
                               }
                             })
      .def_readonly("waypoint", &PeriodResult::waypoint)
      .def_readonly("halt", &PeriodResult::halt)
      .def_readonly("steps", &PeriodResult::steps)
      .def_readonly("step", &PeriodResult::step)
      .def_readonly("axis", &PeriodResult::axis)
      .def_readonly("speed_ratio", &PeriodResult::speed_ratio)
      .def_property_readonly("message", [](const PeriodResult& r) { return describe(r); });

  py::class_<Executor>(m, "TeleopExecutor", "The online executor of manual navigation (sans-IO).")
      .def(py::init([](const Planner& start, const py::dict& limits, const Rates& rates, int max_steps) {
             try {
               return new Executor(start, limits_of(start.model(), limits), rates, max_steps);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("start"), py::arg("limits"), py::arg("rates"), py::arg("max_steps") = 1 << 15)
      .def("period", &Executor::period, py::arg("command"), py::arg("now"))
      .def("lost", &Executor::lost, py::arg("now"))
      .def_property_readonly("targets", [](const Executor& e) { return Counts(e.targets()); })
      .def_property_readonly("history_size", [](const Executor& e) { return e.planner().history_size(); })
      .def_property_readonly("session_start", &Executor::session_start)
      .def_property_readonly("ended", &Executor::ended)
      .def(
          "current", [](const Executor& e) { return planner_current(e.planner()); },
          "(angles, base, joints, deviation) of the arrangement now.")
      .def(
          "replay",
          [](Executor& e, const std::vector<Command>& log,
             const std::function<void(const Command&, const PeriodResult&)>& on_period) {
            try {
              replay(e, log, on_period);
            } catch (const std::invalid_argument& x) {
              throw py::value_error(x.what());
            }
          },
          py::arg("log"), py::arg("on_period"),
          "Flies the log on the control clock, calling on_period(command, result) after every period.");
}

}  // namespace serpentine::python
