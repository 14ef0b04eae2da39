// The AS5048A daisy-chain codec and the simulated chain (docs/design.md §12), in the submodule
// serpentine._core.encoders. Bytes in and out are Python `bytes` (any 1-D byte buffer is
// accepted: bytes, bytearray, memoryview, numpy uint8); angles are numpy (N, 2) arrays.
// serpentine.encoders is the Pythonic layer over this.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "serpentine/encoders/as5048a.hpp"
#include "serpentine/encoders/simulated_chain.hpp"

namespace serpentine::python {

namespace {

namespace enc = serpentine::encoders;

/// A 1-D byte buffer borrowed from Python; `info` keeps the memory alive while it is used.
struct ByteView {
  py::buffer_info info;
  const std::uint8_t* data() const { return static_cast<const std::uint8_t*>(info.ptr); }
  std::size_t size() const { return static_cast<std::size_t>(info.size); }
};

ByteView byte_view(const char* name, const py::buffer& buffer) {
  ByteView view{buffer.request()};
  const bool contiguous = view.info.ndim == 1 && (view.info.size <= 1 || view.info.strides[0] == 1);
  if (view.info.itemsize != 1 || !contiguous)
    throw py::type_error(
        std::string(name) + ": expected bytes (a contiguous 1-D buffer of bytes), got item size " +
        std::to_string(view.info.itemsize) + " and " + std::to_string(view.info.ndim) + " dimension(s)");
  return view;
}

py::bytes to_bytes(const std::vector<std::uint8_t>& data) {
  return py::bytes(reinterpret_cast<const char*>(data.data()), data.size());
}

/// A 16-bit word from a Python int, or ValueError naming the argument.
std::uint16_t word_of(const char* name, long long value, long long max = 0xFFFF) {
  if (value < 0 || value > max) {
    char text[160];
    std::snprintf(text, sizeof text, "%s: expected 0..0x%llX, got %lld", name, max, value);
    throw py::value_error(text);
  }
  return static_cast<std::uint16_t>(value);
}

std::size_t device_count(long long devices) {
  if (devices < 1 || devices > 1 << 16)
    throw py::value_error("devices: expected 1..65536, got " + std::to_string(devices));
  return static_cast<std::size_t>(devices);
}

/// Checks a device index of a simulated chain (the C++ members do not).
std::size_t device_index(const enc::SimulatedChain& chain, long long device) {
  if (device < 0 || device >= static_cast<long long>(chain.devices()))
    throw py::index_error("device: expected 0.." + std::to_string(chain.devices() - 1) + ", got " +
                          std::to_string(device));
  return static_cast<std::size_t>(device);
}

/// The fault's identifier, as the enum value is named in Python.
const char* fault_reason(enc::ChainFault fault) {
  switch (fault) {
    case enc::ChainFault::none:
      return "none";
    case enc::ChainFault::wrong_length:
      return "wrong_length";
    case enc::ChainFault::wrong_shape:
      return "wrong_shape";
    case enc::ChainFault::miso_stuck_low:
      return "miso_stuck_low";
    case enc::ChainFault::miso_stuck_high:
      return "miso_stuck_high";
    case enc::ChainFault::bad_parity:
      return "bad_parity";
    case enc::ChainFault::error_flag:
      return "error_flag";
    case enc::ChainFault::implausible_jump:
      return "implausible_jump";
  }
  return "?";
}

py::object optional_int(int value) { return value < 0 ? py::none() : py::object(py::int_(value)); }

std::string status_repr(const enc::ChainStatus& s) {
  return "ChainStatus(" + std::string(fault_reason(s.fault)) + ": " + enc::describe(s) + ")";
}

}  // namespace

void bind_encoders(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "encoders",
      "AS5048A 14-bit magnetic encoders in one SPI daisy chain: the sans-IO codec and a simulated chain.\n\n"
      "Device 0 is the chip wired to the master's MOSI; the first word received in a window comes from the\n"
      "last device. A response belongs to the command of the previous chip-select window.");

  // --- constants ------------------------------------------------------------------------------
  m.attr("SPI_MODE") = enc::spi_mode;
  m.attr("SPI_MAX_CLOCK_HZ") = enc::spi_max_clock_hz;
  m.attr("BYTES_PER_WORD") = enc::bytes_per_word;
  m.attr("DEFAULT_CHAIN_DEVICES") = enc::default_chain_devices;
  m.attr("COUNTS_PER_REVOLUTION") = enc::counts_per_revolution;
  m.attr("RADIANS_PER_COUNT") = enc::radians_per_count;
  m.attr("DATA_MASK") = enc::data_mask;
  m.attr("ERROR_FLAG_BIT") = enc::error_flag_bit;
  m.attr("PARITY_BIT") = enc::parity_bit;
  m.attr("READ_ANGLE") = enc::command::read_angle;
  m.attr("CLEAR_ERROR_FLAG") = enc::command::clear_error_flag;
  m.attr("READ_DIAGNOSTICS") = enc::command::read_diagnostics;
  m.attr("READ_MAGNITUDE") = enc::command::read_magnitude;
  m.attr("NOP") = enc::command::nop;
  m.attr("ERROR_FRAMING") = enc::error_bits::framing_error;
  m.attr("ERROR_COMMAND_INVALID") = enc::error_bits::command_invalid;
  m.attr("ERROR_PARITY") = enc::error_bits::parity_error;
  py::dict addresses;
  addresses["nop"] = enc::address::nop;
  addresses["clear_error_flag"] = enc::address::clear_error_flag;
  addresses["programming_control"] = enc::address::programming_control;
  addresses["otp_zero_position_high"] = enc::address::otp_zero_position_high;
  addresses["otp_zero_position_low"] = enc::address::otp_zero_position_low;
  addresses["diagnostics_agc"] = enc::address::diagnostics_agc;
  addresses["magnitude"] = enc::address::magnitude;
  addresses["angle"] = enc::address::angle;
  m.attr("ADDRESS") = addresses;

  // --- words ----------------------------------------------------------------------------------
  m.def(
      "has_even_parity", [](long long word) { return enc::has_even_parity(word_of("word", word)); },
      py::arg("word"),
      "True when the 16-bit word, bit 15 included, has an even number of ones (a valid word).");
  m.def(
      "with_parity", [](long long word) { return enc::with_parity(word_of("word", word)); }, py::arg("word"),
      "The word with bit 15 set so that the whole word has even parity (bit 15 of the input is ignored).");
  m.def(
      "read_command",
      [](long long addr) { return enc::read_command(word_of("address", addr, enc::data_mask)); },
      py::arg("address"), "Command word that reads register `address` (0..0x3FFF): read bit and parity set.");
  m.def(
      "write_command",
      [](long long addr) { return enc::write_command(word_of("address", addr, enc::data_mask)); },
      py::arg("address"), "Command word that writes register `address`; the value follows as a data frame.");
  m.def(
      "data_frame", [](long long value) { return enc::data_frame(word_of("value", value, enc::data_mask)); },
      py::arg("value"), "Data frame (bit 14 clear, parity set) carrying `value` (0..0x3FFF) of a write.");
  m.def(
      "response_word",
      [](long long data, bool error_flag) {
        return enc::response_word(word_of("data", data, enc::data_mask), error_flag);
      },
      py::arg("data"), py::arg("error_flag") = false,
      "The response word a chip forms for `data` (0..0x3FFF), e.g. 0x1234 -> 0x9234.");

  py::class_<enc::Response>(m, "Response", "One response word taken apart.")
      .def_readonly("word", &enc::Response::word, "The raw 16-bit word.")
      .def_readonly("parity_ok", &enc::Response::parity_ok, "False: corrupted on the wire, ignore the rest.")
      .def_readonly("error_flag", &enc::Response::error_flag,
                    "Bit 14: the chip latched an earlier host error.")
      .def_readonly("data", &enc::Response::data, "Bits 13..0: angle counts or register content.")
      .def("__repr__", [](const enc::Response& r) {
        char text[96];
        std::snprintf(text, sizeof text, "Response(word=0x%04X, parity_ok=%s, error_flag=%s, data=%u)",
                      r.word, r.parity_ok ? "True" : "False", r.error_flag ? "True" : "False", r.data);
        return std::string(text);
      });
  m.def(
      "decode_response", [](long long word) { return enc::decode_response(word_of("word", word)); },
      py::arg("word"), "Split a response word into parity check, error flag and data.");

  py::class_<enc::ErrorRegister>(m, "ErrorRegister", "Content of the error register (address 0x0001).")
      .def_readonly("framing_error", &enc::ErrorRegister::framing_error,
                    "The clock count of a window was not a multiple of 16.")
      .def_readonly("command_invalid", &enc::ErrorRegister::command_invalid,
                    "Unknown address or a write to a read-only register.")
      .def_readonly("parity_error", &enc::ErrorRegister::parity_error,
                    "A command or data frame with odd parity.")
      .def_property_readonly("any", &enc::ErrorRegister::any, "True when any error bit is set.")
      .def("__repr__", [](const enc::ErrorRegister& e) {
        return std::string("ErrorRegister(framing_error=") + (e.framing_error ? "True" : "False") +
               ", command_invalid=" + (e.command_invalid ? "True" : "False") +
               ", parity_error=" + (e.parity_error ? "True" : "False") + ")";
      });
  m.def(
      "decode_error_register",
      [](long long data) { return enc::decode_error_register(word_of("data", data, enc::data_mask)); },
      py::arg("data"), "The error register's bits from the data of a 0x4001 response.");

  py::class_<enc::Diagnostics>(m, "Diagnostics",
                               "Content of the diagnostics + AGC register (address 0x3FFD).")
      .def(py::init([](int agc, bool ocf, bool cof, bool comp_low, bool comp_high) {
             if (agc < 0 || agc > 255)
               throw py::value_error("agc: expected 0..255, got " + std::to_string(agc));
             return enc::Diagnostics{static_cast<std::uint8_t>(agc), ocf, cof, comp_low, comp_high};
           }),
           py::arg("agc") = 128, py::arg("offset_compensation_finished") = true,
           py::arg("cordic_overflow") = false, py::arg("comp_low") = false, py::arg("comp_high") = false,
           "Diagnostics; the defaults are a healthy chip after start-up (AGC half-way, field in range).")
      .def_readwrite("agc", &enc::Diagnostics::agc, "Automatic gain control: 0 = strong field, 255 = weak.")
      .def_readwrite("offset_compensation_finished", &enc::Diagnostics::offset_compensation_finished,
                     "OCF: the chip has finished its start-up.")
      .def_readwrite("cordic_overflow", &enc::Diagnostics::cordic_overflow,
                     "COF: this sample's angle is invalid.")
      .def_readwrite("comp_low", &enc::Diagnostics::comp_low, "Field too strong (magnet too close).")
      .def_readwrite("comp_high", &enc::Diagnostics::comp_high, "Field too weak (magnet too far or missing).")
      .def_property_readonly("magnetic_field_ok", &enc::Diagnostics::magnetic_field_ok,
                             "True once started, without CORDIC overflow and with the field in range.")
      .def("__repr__", [](const enc::Diagnostics& d) {
        return "Diagnostics(agc=" + std::to_string(d.agc) +
               ", offset_compensation_finished=" + (d.offset_compensation_finished ? "True" : "False") +
               ", cordic_overflow=" + (d.cordic_overflow ? "True" : "False") +
               ", comp_low=" + (d.comp_low ? "True" : "False") +
               ", comp_high=" + (d.comp_high ? "True" : "False") + ")";
      });
  m.def(
      "decode_diagnostics",
      [](long long data) { return enc::decode_diagnostics(word_of("data", data, enc::data_mask)); },
      py::arg("data"), "Diagnostics from the data of a 0x7FFD (read diagnostics) response.");
  m.def("encode_diagnostics", &enc::encode_diagnostics, py::arg("diagnostics"),
        "The register content (data bits) of `diagnostics`.");

  // --- chain windows --------------------------------------------------------------------------
  m.def(
      "chain_bytes", [](long long devices) { return enc::chain_bytes(device_count(devices)); },
      py::arg("devices"), "Bytes of one chip-select window of a chain of `devices` chips (2 per chip).");
  m.def(
      "chain_slot",
      [](long long device, long long devices) {
        const std::size_t n = device_count(devices);
        if (device < 0 || device >= devices)
          throw py::value_error("device: expected 0.." + std::to_string(devices - 1) + ", got " +
                                std::to_string(device));
        return enc::chain_slot(static_cast<std::size_t>(device), n);
      },
      py::arg("device"), py::arg("devices"),
      "Word position of device `device` in a window (MOSI and MISO alike): devices - 1 - device.");
  m.def(
      "chain_command",
      [](long long command, long long devices) {
        const std::size_t n = device_count(devices);
        std::vector<std::uint8_t> mosi(enc::chain_bytes(n));
        enc::write_chain_command(word_of("command", command), n, mosi.data(), mosi.size());
        return to_bytes(mosi);
      },
      py::arg("command"), py::arg("devices"), "MOSI bytes of one window sending `command` to every device.");
  m.def(
      "chain_commands",
      [](const std::vector<long long>& commands) {
        const std::size_t n = device_count(static_cast<long long>(commands.size()));
        std::vector<std::uint16_t> words(n);
        for (std::size_t d = 0; d < n; ++d) words[d] = word_of("commands[d]", commands[d]);
        std::vector<std::uint8_t> mosi(enc::chain_bytes(n));
        enc::write_chain_commands(words.data(), n, mosi.data(), mosi.size());
        return to_bytes(mosi);
      },
      py::arg("commands"), "MOSI bytes of one window sending commands[d] to device d (device 0 first).");
  m.def(
      "chain_words",
      [](const py::buffer& miso, long long devices) {
        const ByteView view = byte_view("miso", miso);
        const std::size_t n = device_count(devices);
        std::vector<std::uint16_t> words(n);
        if (!enc::read_chain_words(view.data(), view.size(), n, words.data()))
          throw py::value_error("miso: expected " + std::to_string(enc::chain_bytes(n)) + " bytes (" +
                                std::to_string(n) + " devices), got " + std::to_string(view.size()));
        return words;
      },
      py::arg("miso"), py::arg("devices"),
      "Split one MISO window into the response word of every device, device 0 first.");

  py::enum_<enc::ChainFault>(m, "ChainFault", "Why a window was rejected, in the order the checks run.")
      .value("none", enc::ChainFault::none)
      .value("wrong_length", enc::ChainFault::wrong_length)
      .value("wrong_shape", enc::ChainFault::wrong_shape)
      .value("miso_stuck_low", enc::ChainFault::miso_stuck_low)
      .value("miso_stuck_high", enc::ChainFault::miso_stuck_high)
      .value("bad_parity", enc::ChainFault::bad_parity)
      .value("error_flag", enc::ChainFault::error_flag)
      .value("implausible_jump", enc::ChainFault::implausible_jump);

  py::class_<enc::ChainStatus>(m, "ChainStatus", "Outcome of checking or decoding one window.")
      .def_readonly("fault", &enc::ChainStatus::fault, "ChainFault.none when the window is good.")
      .def_property_readonly(
          "reason", [](const enc::ChainStatus& s) { return fault_reason(s.fault); },
          "The fault's name: 'none', 'bad_parity', 'error_flag', ...")
      .def_property_readonly("ok", &enc::ChainStatus::ok)
      .def_property_readonly(
          "device", [](const enc::ChainStatus& s) { return optional_int(s.device); },
          "First device at fault (chain order, device 0 at MOSI), or None for a whole-window fault.")
      .def_readonly("devices_at_fault", &enc::ChainStatus::devices_at_fault,
                    "bad_parity / error_flag / implausible_jump: how many devices.")
      .def_readonly("word", &enc::ChainStatus::word, "Raw response word of `device`.")
      .def_readonly("expected", &enc::ChainStatus::expected, "wrong_length: bytes; wrong_shape: rows.")
      .def_readonly("received", &enc::ChainStatus::received, "wrong_length: bytes; wrong_shape: rows.")
      .def_property_readonly(
          "joint", [](const enc::ChainStatus& s) { return optional_int(s.joint); },
          "implausible_jump: row (0-based joint) of the angle that jumped.")
      .def_property_readonly(
          "axis",
          [](const enc::ChainStatus& s) -> py::object {
            if (s.fault != enc::ChainFault::implausible_jump) return py::none();
            return py::str(axis_name(s.axis));
          },
          "implausible_jump: 'yaw' or 'pitch'.")
      .def_readonly("from_angle", &enc::ChainStatus::from, "implausible_jump: previous angle, rad.")
      .def_readonly("to_angle", &enc::ChainStatus::to, "implausible_jump: rejected angle, rad.")
      .def_readonly("limit", &enc::ChainStatus::limit, "implausible_jump: allowed change per sample, rad.")
      .def_property_readonly(
          "message", [](const enc::ChainStatus& s) { return enc::describe(s); }, "The status in words.")
      .def("__repr__", &status_repr);

  m.def(
      "check_chain_window",
      [](const py::buffer& miso, long long devices) {
        const ByteView view = byte_view("miso", miso);
        return enc::check_chain_window(view.data(), view.size(), device_count(devices));
      },
      py::arg("miso"), py::arg("devices"),
      "Check one MISO window: length, MISO stuck low/high, parity (before error flags), error flags.");

  // --- decoder --------------------------------------------------------------------------------
  py::class_<enc::ChainDecoder>(
      m, "ChainDecoder", "Decodes the MISO window answering the read-angle commands into (N, 2) angles.")
      .def(py::init([](int joints, const std::vector<int>& joint, const std::vector<int>& axis,
                       const std::vector<int>& direction, const std::vector<long long>& zero_offset,
                       double max_jump) {
             const std::size_t devices = joint.size();
             if (axis.size() != devices || direction.size() != devices || zero_offset.size() != devices)
               throw py::value_error(
                   "ChainLayout: joint, axis, direction and zero_offset must have one entry per "
                   "device; got " +
                   std::to_string(joint.size()) + ", " + std::to_string(axis.size()) + ", " +
                   std::to_string(direction.size()) + ", " + std::to_string(zero_offset.size()));
             enc::ChainLayout layout;
             layout.joints = joints;
             layout.max_jump = max_jump;
             for (std::size_t d = 0; d < devices; ++d) {
               if (axis[d] != 0 && axis[d] != 1)
                 throw py::value_error("ChainLayout: channels[" + std::to_string(d) + "].axis = " +
                                       std::to_string(axis[d]) + ": expected 0 (yaw) or 1 (pitch)");
               if (zero_offset[d] < 0 || zero_offset[d] >= enc::counts_per_revolution)
                 throw py::value_error("ChainLayout: channels[" + std::to_string(d) + "].zero_offset = " +
                                       std::to_string(zero_offset[d]) + ": expected 0..16383");
               layout.channels.push_back(enc::EncoderChannel{joint[d], static_cast<Axis>(axis[d]),
                                                             direction[d],
                                                             static_cast<std::uint16_t>(zero_offset[d])});
             }
             try {
               return enc::ChainDecoder(std::move(layout));
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("joints"), py::arg("joint"), py::arg("axis"), py::arg("direction"), py::arg("zero_offset"),
           py::arg("max_jump") = std::numeric_limits<double>::infinity(),
           "Build from the chain layout, one entry per device in chain order (device 0 at MOSI):\n"
           "joint (0-based row), axis (0 yaw, 1 pitch), direction (+1/-1), zero_offset (counts at zero "
           "angle);\n"
           "max_jump: largest plausible change of an angle per sample, rad (infinity disables the check).\n"
           "Raises ValueError naming the channel at fault.")
      .def_property_readonly("joints", &enc::ChainDecoder::joints, "N: rows of the angles.")
      .def_property_readonly("devices", &enc::ChainDecoder::devices, "Chips in the chain (2N).")
      .def_property_readonly("window_bytes", &enc::ChainDecoder::window_bytes,
                             "Bytes per chip-select window.")
      .def_property_readonly(
          "max_jump", [](const enc::ChainDecoder& d) { return d.layout().max_jump; },
          "Largest plausible change of an angle per sample, rad.")
      .def_property_readonly(
          "channels",
          [](const enc::ChainDecoder& d) {
            py::list out;
            for (const enc::EncoderChannel& c : d.layout().channels)
              out.append(py::make_tuple(c.joint, axis_name(c.axis), c.direction, c.zero_offset));
            return out;
          },
          "Per device: (joint 0-based, 'yaw'/'pitch', direction, zero_offset).")
      .def(
          "decode",
          [](const enc::ChainDecoder& d, const py::buffer& miso, const py::object& previous) {
            const ByteView view = byte_view("miso", miso);
            Angles angles = Angles::Constant(d.joints(), 2, std::numeric_limits<double>::quiet_NaN());
            enc::ChainStatus status;
            if (previous.is_none()) {
              status = d.decode(view.data(), view.size(), angles);
            } else {
              const Array prev = previous.cast<Array>();
              require_shape("previous", prev, {d.joints(), 2});
              Eigen::Map<const Angles> before(prev.data(), d.joints(), 2);
              status = d.decode(view.data(), view.size(), before, angles);
            }
            const py::object out = status.ok() ? py::cast(angles) : py::none();
            return py::tuple(py::make_tuple(status, out));
          },
          py::arg("miso"), py::arg("previous") = py::none(),
          "Decode one window: -> (ChainStatus, angles (N, 2) rad in (-pi, pi], or None when rejected).\n"
          "With `previous` (the last accepted angles, NaN = unknown) a change beyond max_jump is rejected.")
      .def(
          "angle_of",
          [](const enc::ChainDecoder& d, long long device, long long counts) {
            if (device < 0 || device >= static_cast<long long>(d.devices()))
              throw py::index_error("device: expected 0.." + std::to_string(d.devices() - 1) + ", got " +
                                    std::to_string(device));
            return enc::channel_angle(d.layout().channels[static_cast<std::size_t>(device)],
                                      word_of("counts", counts, enc::data_mask));
          },
          py::arg("device"), py::arg("counts"),
          "Angle (rad, (-pi, pi]) of raw `counts` of `device` after its zero offset and direction.");

  // --- simulated chain ------------------------------------------------------------------------
  py::enum_<enc::MisoLine>(m, "MisoLine", "What the MISO line does regardless of the chips.")
      .value("normal", enc::MisoLine::normal)
      .value("stuck_low", enc::MisoLine::stuck_low)
      .value("stuck_high", enc::MisoLine::stuck_high);

  using Sim = enc::SimulatedChain;
  py::class_<Sim>(m, "SimulatedChain",
                  "A daisy chain of simulated AS5048A chips: shift register, pipeline, error register,\n"
                  "diagnostics, OTP zero position, noise and fault injection. `transfer` is one window.")
      .def(py::init([](long long devices, std::uint64_t seed) { return Sim(device_count(devices), seed); }),
           py::arg("devices") = enc::default_chain_devices, py::arg("seed") = 1,
           "A chain of `devices` chips at power-up (every chip answers 0x0000); `seed` seeds the noise.")
      .def_property_readonly("devices", &Sim::devices)
      .def_property_readonly("window_bytes", &Sim::window_bytes,
                             "Bytes of a well-formed window (2 per chip).")
      .def_property_readonly("windows", &Sim::windows, "Windows clocked so far.")
      .def(
          "transfer",
          [](Sim& s, const py::buffer& mosi) {
            const ByteView view = byte_view("mosi", mosi);
            std::vector<std::uint8_t> miso(view.size());
            s.transfer(view.data(), miso.data(), view.size());
            return to_bytes(miso);
          },
          py::arg("mosi"), "One chip-select window: clock `mosi` in, return the MISO bytes (same length).")
      .def(
          "set_angle",
          [](Sim& s, long long device, double counts) { s.set_angle(device_index(s, device), counts); },
          py::arg("device"), py::arg("counts"),
          "True mechanical angle of `device`, counts (fractions allowed).")
      .def(
          "angle", [](const Sim& s, long long device) { return s.angle(device_index(s, device)); },
          py::arg("device"), "True mechanical angle of `device`, counts.")
      .def(
          "set_angles",
          [](Sim& s, const std::vector<double>& counts) {
            if (counts.size() != s.devices())
              throw py::value_error("counts: expected " + std::to_string(s.devices()) + " values, got " +
                                    std::to_string(counts.size()));
            for (std::size_t d = 0; d < counts.size(); ++d) s.set_angle(d, counts[d]);
          },
          py::arg("counts"), "True angles of every device, counts, device 0 first.")
      .def(
          "set_noise",
          [](Sim& s, double stddev) {
            if (!(stddev >= 0.0) || !std::isfinite(stddev))
              throw py::value_error("stddev_counts: expected a finite value >= 0, got " +
                                    std::to_string(stddev));
            s.set_noise(stddev);
          },
          py::arg("stddev_counts"), "Standard deviation of Gaussian noise on every angle sample, counts.")
      .def(
          "set_diagnostics",
          [](Sim& s, long long device, const enc::Diagnostics& d) {
            s.set_diagnostics(device_index(s, device), d);
          },
          py::arg("device"), py::arg("diagnostics"), "What `device` reports in its diagnostics register.")
      .def(
          "set_agc",
          [](Sim& s, long long device, int agc) {
            if (agc < 0 || agc > 255)
              throw py::value_error("agc: expected 0..255, got " + std::to_string(agc));
            s.set_agc(device_index(s, device), static_cast<std::uint8_t>(agc));
          },
          py::arg("device"), py::arg("agc"), "AGC value (0..255) of `device`.")
      .def(
          "set_magnitude",
          [](Sim& s, long long device, long long magnitude) {
            s.set_magnitude(device_index(s, device), word_of("magnitude", magnitude, enc::data_mask));
          },
          py::arg("device"), py::arg("magnitude"), "CORDIC magnitude (0..0x3FFF) of `device`.")
      .def("set_miso", &Sim::set_miso, py::arg("line"), "Fault: MISO normal, stuck low or stuck high.")
      .def(
          "flip_bit_in_next_response",
          [](Sim& s, long long device, int bit) {
            if (bit < 0 || bit > 15) throw py::value_error("bit: expected 0..15, got " + std::to_string(bit));
            s.flip_bit_in_next_response(device_index(s, device), bit);
          },
          py::arg("device"), py::arg("bit") = 0,
          "Fault: flip bit `bit` of the next response `device` shifts out (a parity error at the host).")
      .def(
          "raise_error_flag",
          [](Sim& s, long long device, long long bits) {
            s.raise_error_flag(device_index(s, device), word_of("bits", bits, 0x7));
          },
          py::arg("device"), py::arg("bits") = enc::error_bits::command_invalid,
          "Fault: latch error register `bits` in `device`; the flag shows at once and stays until read "
          "(0x4001).")
      .def(
          "set_stale",
          [](Sim& s, long long device, bool stale) { s.set_stale(device_index(s, device), stale); },
          py::arg("device"), py::arg("stale") = true,
          "Fault: a stale chip keeps answering the angle it last latched, whatever the magnet does.")
      .def(
          "error_register",
          [](const Sim& s, long long device) { return s.error_register(device_index(s, device)); },
          py::arg("device"), "Error register bits as `device` holds them.")
      .def(
          "last_command",
          [](const Sim& s, long long device) { return s.last_command(device_index(s, device)); },
          py::arg("device"), "The word `device` executed at the end of the last window.")
      .def(
          "pending_response",
          [](const Sim& s, long long device) { return s.pending_response(device_index(s, device)); },
          py::arg("device"), "The response `device` will shift out in the next window.")
      .def(
          "zero_position",
          [](const Sim& s, long long device) { return s.zero_position(device_index(s, device)); },
          py::arg("device"), "OTP zero position (counts) programmed into `device`.");
}

}  // namespace serpentine::python
