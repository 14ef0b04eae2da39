#pragma once
// What the binding files of serpentine._core.canopen share: argument checks that raise ValueError
// naming the argument, the expected range and what came, and the frame conversions. Internal to
// cpp/src/python (not an API).

#include <pybind11/pybind11.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/drive_simulator.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::python::canopen_binding {

namespace py = pybind11;
namespace co = serpentine::canopen;

// --- argument checks: ValueError naming the argument, what was expected and what came ------------

template <typename T>
T checked(const char* name, long long value, long long lo, long long hi) {
  if (value < lo || value > hi) {
    char text[200];
    if (hi > 999 && lo >= 0)
      std::snprintf(text, sizeof text, "%s: expected 0x%llX..0x%llX, got %lld", name, lo, hi, value);
    else
      std::snprintf(text, sizeof text, "%s: expected %lld..%lld, got %lld", name, lo, hi, value);
    throw py::value_error(text);
  }
  return static_cast<T>(value);
}

inline std::uint8_t node_of(long long node) {
  return checked<std::uint8_t>("node", node, 1, co::max_node_id);
}
inline std::uint8_t u8_of(const char* name, long long v) { return checked<std::uint8_t>(name, v, 0, 0xFF); }
inline std::uint16_t u16_of(const char* name, long long v) {
  return checked<std::uint16_t>(name, v, 0, 0xFFFF);
}
inline std::uint32_t u32_of(const char* name, long long v) {
  return checked<std::uint32_t>(name, v, 0, 0xFFFFFFFFLL);
}
inline std::int32_t i32_of(const char* name, long long v) {
  return checked<std::int32_t>(name, v, std::numeric_limits<std::int32_t>::min(),
                               std::numeric_limits<std::int32_t>::max());
}

/// Data bytes from bytes, bytearray, memoryview or a sequence of ints 0..255; at most 8.
inline std::vector<std::uint8_t> bytes_of(const char* name, const py::object& data) {
  std::vector<std::uint8_t> out;
  if (py::isinstance<py::bytes>(data) || py::isinstance<py::bytearray>(data) ||
      py::isinstance<py::memoryview>(data)) {
    const auto raw = py::reinterpret_steal<py::object>(PyBytes_FromObject(data.ptr()));
    if (!raw) throw py::error_already_set();
    const std::string s = raw.cast<std::string>();
    out.assign(s.begin(), s.end());
  } else if (py::isinstance<py::str>(data)) {
    throw py::type_error(std::string(name) + ": expected bytes or a sequence of ints 0..255, got str");
  } else {
    for (const py::handle item : data) out.push_back(u8_of(name, item.cast<long long>()));
  }
  if (out.size() > 8)
    throw py::value_error(std::string(name) + ": expected at most 8 bytes (classical CAN), got " +
                          std::to_string(out.size()));
  return out;
}

inline co::CanFrame make_frame(long long id, const py::object& data) {
  co::CanFrame frame;
  frame.id = checked<std::uint32_t>("id", id, 0, co::max_standard_id);
  const std::vector<std::uint8_t> bytes = bytes_of("data", data);
  frame.dlc = static_cast<std::uint8_t>(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) frame.data[i] = bytes[i];
  return frame;
}

inline py::bytes data_of(const co::CanFrame& f) {
  return py::bytes(reinterpret_cast<const char*>(f.data.data()), f.dlc <= 8 ? f.dlc : 8);
}

inline std::string hex_bytes(const std::uint8_t* data, std::size_t n) {
  std::string out;
  char b[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, i ? " %02X" : "%02X", data[i]);
    out += b;
  }
  return out;
}

inline std::string frame_repr(const co::CanFrame& f) {
  char id[16];
  std::snprintf(id, sizeof id, "0x%03X", f.id);
  const std::string data = hex_bytes(f.data.data(), f.dlc <= 8 ? f.dlc : 8);
  return std::string("CanFrame(") + id + ", [" + std::to_string(f.dlc) + "]" + (data.empty() ? "" : " ") +
         data + ")";
}

inline std::string hex(std::uint32_t value, int digits) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%0*X", digits, value);
  return text;
}

/// Every frame due by `now_ns`, however many there are (a DriveSimulator holds at most 64).
template <typename Source>
inline std::vector<co::CanFrame> collect_all(Source& source, std::int64_t now_ns) {
  std::vector<co::CanFrame> out;
  std::array<co::CanFrame, co::DriveSimulator::outbox_capacity> buffer;
  std::size_t n;
  while ((n = source.collect(now_ns, buffer.data(), buffer.size())) > 0)
    out.insert(out.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

/// A parsed candump line that owns its interface name (ParsedFrame's view points into the line).
struct ParsedLine {
  co::ParsedFrame parsed;
  std::string interface;
};

template <typename T, typename Decode>
inline py::object decoded(const co::CanFrame& frame, Decode decode) {
  T value;
  if (!decode(frame, value)) return py::none();
  return py::cast(value);
}

inline py::object optional_u16(const std::optional<std::uint16_t>& v) {
  return v ? py::object(py::int_(*v)) : py::none();
}

inline co::DriveSimulator& drive_at(co::DriveNetwork& net, long long i) {
  const long long n = static_cast<long long>(net.size());
  if (i < 0) i += n;
  if (i < 0 || i >= n)
    throw py::index_error("drive index: expected 0.." + std::to_string(n - 1) + " (or negative), got " +
                          std::to_string(i));
  return net[static_cast<std::size_t>(i)];
}

inline constexpr long long i32_min = std::numeric_limits<std::int32_t>::min();
inline constexpr long long i32_max = std::numeric_limits<std::int32_t>::max();
inline constexpr long long u32_max = 0xFFFFFFFFLL;
inline constexpr long long i64_max = std::numeric_limits<std::int64_t>::max();

}  // namespace serpentine::python::canopen_binding
