#pragma once
// CAN frames as CANopen uses them (docs/design.md §9.1): 11-bit ids, up to 8 data bytes, the COB-id
// layout of the CiA 301 predefined connection set, little-endian payloads, and candump text
// for logs and fixtures. Nothing here allocates or throws, so it can sit in the real-time loop.

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <ostream>
#include <string_view>

namespace serpentine::canopen {

/// One classical CAN data frame with an 11-bit identifier. Bytes past `dlc` are kept zero by
/// every function here but carry no meaning.
struct CanFrame {
  std::uint32_t id = 0;
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, 8> data{};
};

inline constexpr std::uint32_t max_standard_id = 0x7FF;
inline constexpr std::uint8_t max_node_id = 127;

/// CANopen node ids are 1..127; 0 addresses every node in NMT and is never a device.
constexpr bool valid_node_id(unsigned node) noexcept { return node >= 1 && node <= max_node_id; }

/// Equal when id, dlc and the first `dlc` bytes agree: the padding is not part of the frame.
inline bool operator==(const CanFrame& a, const CanFrame& b) noexcept {
  if (a.id != b.id || a.dlc != b.dlc) return false;
  for (std::size_t i = 0; i < a.dlc && i < a.data.size(); ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}
inline bool operator!=(const CanFrame& a, const CanFrame& b) noexcept { return !(a == b); }

/// A frame from its id and up to 8 bytes (extra bytes are cut off, the dlc says how many stayed).
inline CanFrame make_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) noexcept {
  CanFrame frame;
  frame.id = id;
  for (std::uint8_t b : bytes) {
    if (frame.dlc == frame.data.size()) break;
    frame.data[frame.dlc++] = b;
  }
  return frame;
}

// ---------------------------------------------------------------------------------------------
// COB ids of the predefined connection set.

namespace cob {
inline constexpr std::uint32_t nmt = 0x000;
inline constexpr std::uint32_t sync = 0x080;
constexpr std::uint32_t emcy(std::uint8_t node) noexcept { return 0x080u + node; }
/// TPDO1..4 at 0x180/0x280/0x380/0x480 + node.
constexpr std::uint32_t tpdo(int number, std::uint8_t node) noexcept {
  return 0x080u + 0x100u * static_cast<std::uint32_t>(number) + node;
}
/// RPDO1..4 at 0x200/0x300/0x400/0x500 + node.
constexpr std::uint32_t rpdo(int number, std::uint8_t node) noexcept {
  return 0x100u + 0x100u * static_cast<std::uint32_t>(number) + node;
}
/// Server -> client (the drive's answers).
constexpr std::uint32_t sdo_tx(std::uint8_t node) noexcept { return 0x580u + node; }
/// Client -> server (the host's requests).
constexpr std::uint32_t sdo_rx(std::uint8_t node) noexcept { return 0x600u + node; }
constexpr std::uint32_t heartbeat(std::uint8_t node) noexcept { return 0x700u + node; }
}  // namespace cob

enum class CobFunction : std::uint8_t {
  nmt,
  sync,
  emcy,
  tpdo1,
  tpdo2,
  tpdo3,
  tpdo4,
  rpdo1,
  rpdo2,
  rpdo3,
  rpdo4,
  sdo_tx,
  sdo_rx,
  heartbeat,
  other,  ///< TIME, LSS, an id out of the 11-bit range, or a node-specific id with node 0
};

struct CobId {
  CobFunction function = CobFunction::other;
  std::uint8_t node = 0;  ///< 0 for the broadcast objects NMT and SYNC
};

/// What a received id is: the 4-bit function code is id >> 7, the node the low 7 bits.
constexpr CobId classify(std::uint32_t id) noexcept {
  if (id > max_standard_id) return {};
  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  const std::uint32_t function = id >> 7;
  if (id == cob::nmt) return {CobFunction::nmt, 0};
  if (id == cob::sync) return {CobFunction::sync, 0};
  if (node == 0) return {};
  switch (function) {
    case 0x1:
      return {CobFunction::emcy, node};
    case 0x3:
      return {CobFunction::tpdo1, node};
    case 0x4:
      return {CobFunction::rpdo1, node};
    case 0x5:
      return {CobFunction::tpdo2, node};
    case 0x6:
      return {CobFunction::rpdo2, node};
    case 0x7:
      return {CobFunction::tpdo3, node};
    case 0x8:
      return {CobFunction::rpdo3, node};
    case 0x9:
      return {CobFunction::tpdo4, node};
    case 0xA:
      return {CobFunction::rpdo4, node};
    case 0xB:
      return {CobFunction::sdo_tx, node};
    case 0xC:
      return {CobFunction::sdo_rx, node};
    case 0xE:
      return {CobFunction::heartbeat, node};
    default:
      return {};
  }
}

inline const char* cob_function_name(CobFunction function) noexcept {
  switch (function) {
    case CobFunction::nmt:
      return "NMT";
    case CobFunction::sync:
      return "SYNC";
    case CobFunction::emcy:
      return "EMCY";
    case CobFunction::tpdo1:
      return "TPDO1";
    case CobFunction::tpdo2:
      return "TPDO2";
    case CobFunction::tpdo3:
      return "TPDO3";
    case CobFunction::tpdo4:
      return "TPDO4";
    case CobFunction::rpdo1:
      return "RPDO1";
    case CobFunction::rpdo2:
      return "RPDO2";
    case CobFunction::rpdo3:
      return "RPDO3";
    case CobFunction::rpdo4:
      return "RPDO4";
    case CobFunction::sdo_tx:
      return "SDO tx";
    case CobFunction::sdo_rx:
      return "SDO rx";
    case CobFunction::heartbeat:
      return "heartbeat";
    case CobFunction::other:
      return "other";
  }
  return "other";
}

// ---------------------------------------------------------------------------------------------
// Little-endian payloads: CANopen puts every multi-byte value least significant byte first.

inline void put_u8(std::uint8_t* at, std::uint8_t value) noexcept { at[0] = value; }
inline void put_u16(std::uint8_t* at, std::uint16_t value) noexcept {
  at[0] = static_cast<std::uint8_t>(value);
  at[1] = static_cast<std::uint8_t>(value >> 8);
}
inline void put_u32(std::uint8_t* at, std::uint32_t value) noexcept {
  for (int i = 0; i < 4; ++i) at[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
inline void put_i32(std::uint8_t* at, std::int32_t value) noexcept {
  put_u32(at, static_cast<std::uint32_t>(value));
}
/// The low `bytes` (1..4) bytes of `value`.
inline void put_le(std::uint8_t* at, std::uint32_t value, std::size_t bytes) noexcept {
  for (std::size_t i = 0; i < bytes && i < 4; ++i) at[i] = static_cast<std::uint8_t>(value >> (8 * i));
}

inline std::uint8_t get_u8(const std::uint8_t* at) noexcept { return at[0]; }
inline std::uint16_t get_u16(const std::uint8_t* at) noexcept {
  return static_cast<std::uint16_t>(at[0] | (at[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* at) noexcept {
  std::uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= static_cast<std::uint32_t>(at[i]) << (8 * i);
  return value;
}
inline std::int32_t get_i32(const std::uint8_t* at) noexcept {
  return static_cast<std::int32_t>(get_u32(at));
}
/// `bytes` (1..4) bytes as an unsigned value.
inline std::uint32_t get_le(const std::uint8_t* at, std::size_t bytes) noexcept {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < bytes && i < 4; ++i) value |= static_cast<std::uint32_t>(at[i]) << (8 * i);
  return value;
}

/// A signed object (INTEGER8/16/32) carried in the low `bytes` bytes of `raw`.
constexpr std::int32_t sign_extend(std::uint32_t raw, std::size_t bytes) noexcept {
  if (bytes == 0 || bytes >= 4) return static_cast<std::int32_t>(raw);
  const std::uint32_t sign = 1u << (8 * bytes - 1);
  const std::uint32_t mask = (sign << 1) - 1;
  raw &= mask;
  return static_cast<std::int32_t>((raw ^ sign) - sign);
}

// ---------------------------------------------------------------------------------------------
// candump text. Fixed-size results so that a logger in the control loop does not allocate.

/// Formatted text of one frame; `view()` stays valid as long as the object lives.
struct FrameText {
  std::array<char, 96> chars{};
  std::size_t size = 0;
  std::string_view view() const noexcept { return {chars.data(), size}; }
  operator std::string_view() const noexcept { return view(); }
};

namespace detail {
inline constexpr char hex_digits[] = "0123456789ABCDEF";

inline void append(FrameText& text, char c) noexcept {
  if (text.size < text.chars.size()) text.chars[text.size++] = c;
}
inline void append(FrameText& text, std::string_view s) noexcept {
  for (char c : s) append(text, c);
}
inline void append_hex(FrameText& text, std::uint32_t value, int digits) noexcept {
  for (int i = digits - 1; i >= 0; --i) append(text, hex_digits[(value >> (4 * i)) & 0xF]);
}
inline void append_decimal(FrameText& text, std::uint64_t value, int min_digits) noexcept {
  char digits[20];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0 && n < 20);
  for (int i = n; i < min_digits; ++i) append(text, '0');
  while (n > 0) append(text, digits[--n]);
}
// Linux interface names are at most 15 characters (IFNAMSIZ - 1); longer input is cut.
inline std::string_view interface_name(std::string_view name) noexcept { return name.substr(0, 15); }
}  // namespace detail

/// candump's default layout: "can0  601   [8]  2F 60 60 00 01 00 00 00".
inline FrameText format_candump(const CanFrame& frame, std::string_view interface = "can0") noexcept {
  FrameText text;
  detail::append(text, detail::interface_name(interface));
  detail::append(text, "  ");
  detail::append_hex(text, frame.id & max_standard_id, 3);
  detail::append(text, "   [");
  const std::size_t dlc = frame.dlc <= 8 ? frame.dlc : 8;
  detail::append(text, static_cast<char>('0' + dlc));
  detail::append(text, ']');
  for (std::size_t i = 0; i < dlc; ++i) {
    detail::append(text, i == 0 ? "  " : " ");
    detail::append_hex(text, frame.data[i], 2);
  }
  return text;
}

/// candump's log-file layout (`candump -l`, read back by `canplayer`):
/// "(1436509052.249713) can0 601#2F60600001000000"; the time is printed in microseconds.
inline FrameText format_candump_log(const CanFrame& frame, std::int64_t time_ns,
                                    std::string_view interface = "can0") noexcept {
  FrameText text;
  detail::append(text, '(');
  std::uint64_t magnitude;
  if (time_ns < 0) {
    detail::append(text, '-');
    magnitude = static_cast<std::uint64_t>(-(time_ns + 1)) + 1;  // no overflow at INT64_MIN
  } else {
    magnitude = static_cast<std::uint64_t>(time_ns);
  }
  const std::uint64_t micros = magnitude / 1000;
  detail::append_decimal(text, micros / 1000000, 1);
  detail::append(text, '.');
  detail::append_decimal(text, micros % 1000000, 6);
  detail::append(text, ") ");
  detail::append(text, detail::interface_name(interface));
  detail::append(text, ' ');
  detail::append_hex(text, frame.id & max_standard_id, 3);
  detail::append(text, '#');
  const std::size_t dlc = frame.dlc <= 8 ? frame.dlc : 8;
  for (std::size_t i = 0; i < dlc; ++i) detail::append_hex(text, frame.data[i], 2);
  return text;
}

/// For test failure messages and ad-hoc logging.
inline std::ostream& operator<<(std::ostream& out, const CanFrame& frame) {
  return out << format_candump(frame).view();
}

// ---------------------------------------------------------------------------------------------
// Parsing candump lines: the log format "(t) can0 601#2F60..." and the default format
// "can0  601   [8]  2F 60 ...", each with or without a leading "(t)".

enum class ParseError : std::uint8_t {
  none,
  empty_line,
  bad_timestamp,
  missing_interface,
  missing_id,
  bad_id,
  extended_id,
  remote_frame,
  fd_frame,
  bad_dlc,
  bad_data,
  too_many_bytes,
  dlc_mismatch,
  trailing_characters,
};

inline const char* parse_error_message(ParseError error) noexcept {
  switch (error) {
    case ParseError::none:
      return "no error";
    case ParseError::empty_line:
      return "empty line";
    case ParseError::bad_timestamp:
      return "timestamp is not of the form (seconds.fraction)";
    case ParseError::missing_interface:
      return "interface name missing before the frame";
    case ParseError::missing_id:
      return "CAN id missing";
    case ParseError::bad_id:
      return "CAN id is not a 3-digit hex number in 000..7FF";
    case ParseError::extended_id:
      return "29-bit extended CAN ids are not supported (CANopen uses 11-bit ids)";
    case ParseError::remote_frame:
      return "remote frames are not supported";
    case ParseError::fd_frame:
      return "CAN FD frames are not supported";
    case ParseError::bad_dlc:
      return "data length is not of the form [0]..[8]";
    case ParseError::bad_data:
      return "data is not a sequence of two-digit hex bytes";
    case ParseError::too_many_bytes:
      return "more than 8 data bytes";
    case ParseError::dlc_mismatch:
      return "number of data bytes differs from the data length code";
    case ParseError::trailing_characters:
      return "unexpected characters after the frame";
  }
  return "unknown parse error";
}

struct ParsedFrame {
  ParseError error = ParseError::none;
  std::size_t column = 0;  ///< 0-based offset into the line where the error was found
  CanFrame frame{};
  bool has_time = false;
  std::int64_t time_ns = 0;    ///< from the "(seconds.fraction)" prefix, when present
  std::string_view interface;  ///< points into the parsed line
  explicit operator bool() const noexcept { return error == ParseError::none; }
  const char* message() const noexcept { return parse_error_message(error); }
};

namespace detail {
inline int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}
inline bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// A cursor over the line that remembers where it is, for error columns.
struct Scanner {
  std::string_view line;
  std::size_t pos = 0;
  bool done() const noexcept { return pos >= line.size(); }
  char peek() const noexcept { return done() ? '\0' : line[pos]; }
  void skip_spaces() noexcept {
    while (!done() && is_space(line[pos])) ++pos;
  }
  std::string_view token() noexcept {
    const std::size_t start = pos;
    while (!done() && !is_space(line[pos])) ++pos;
    return line.substr(start, pos - start);
  }
};

inline ParsedFrame parse_failure(ParseError error, std::size_t column) noexcept {
  ParsedFrame parsed;
  parsed.error = error;
  parsed.column = column;
  return parsed;
}

// 1..8 hex digits; the caller tells standard from extended notation by the digit count.
inline bool parse_hex_id(std::string_view s, std::uint32_t& id) noexcept {
  if (s.empty() || s.size() > 8) return false;
  id = 0;
  for (char c : s) {
    const int v = hex_value(c);
    if (v < 0) return false;
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  return true;
}
}  // namespace detail

/// Parses one candump line. Never throws; on failure `error` and `column` say what and where.
inline ParsedFrame parse_candump(std::string_view line) noexcept {
  using detail::parse_failure;
  detail::Scanner in{line};
  ParsedFrame parsed;
  in.skip_spaces();
  if (in.done()) return parse_failure(ParseError::empty_line, in.pos);

  if (in.peek() == '(') {
    const std::size_t start = in.pos++;
    std::uint64_t seconds = 0, fraction = 0;
    int seconds_digits = 0, fraction_digits = 0;
    while (!in.done() && in.peek() >= '0' && in.peek() <= '9' && seconds_digits < 12) {
      seconds = seconds * 10 + static_cast<std::uint64_t>(in.line[in.pos++] - '0');
      ++seconds_digits;
    }
    if (seconds_digits == 0) return parse_failure(ParseError::bad_timestamp, in.pos);
    if (in.peek() == '.') {
      ++in.pos;
      while (!in.done() && in.peek() >= '0' && in.peek() <= '9') {
        // Digits beyond nanoseconds carry nothing we can represent; they are read and dropped.
        if (fraction_digits < 9) fraction = fraction * 10 + static_cast<std::uint64_t>(in.peek() - '0');
        ++fraction_digits;
        ++in.pos;
      }
      if (fraction_digits == 0) return parse_failure(ParseError::bad_timestamp, in.pos);
    }
    if (in.peek() != ')') return parse_failure(ParseError::bad_timestamp, in.done() ? start : in.pos);
    ++in.pos;
    for (int i = fraction_digits; i < 9; ++i) fraction *= 10;
    parsed.has_time = true;
    parsed.time_ns = static_cast<std::int64_t>(seconds * 1000000000ull + fraction);
    in.skip_spaces();
  }

  const std::size_t interface_column = in.pos;
  const std::string_view interface = in.token();
  if (interface.empty() || interface.find('#') != std::string_view::npos)
    return parse_failure(ParseError::missing_interface, interface_column);
  parsed.interface = interface;
  in.skip_spaces();
  if (in.done()) return parse_failure(ParseError::missing_id, in.pos);

  const std::size_t frame_column = in.pos;
  const std::string_view frame_token = in.token();
  const std::size_t hash = frame_token.find('#');
  CanFrame& frame = parsed.frame;

  if (hash != std::string_view::npos) {
    // Compact form id#data: exactly 3 hex digits for a standard id, 8 for an extended one.
    const std::string_view id_text = frame_token.substr(0, hash);
    std::uint32_t id = 0;
    if (!detail::parse_hex_id(id_text, id)) return parse_failure(ParseError::bad_id, frame_column);
    if (id_text.size() == 8) return parse_failure(ParseError::extended_id, frame_column);
    if (id_text.size() != 3 || id > max_standard_id) return parse_failure(ParseError::bad_id, frame_column);
    frame.id = id;
    std::size_t i = hash + 1;
    if (i < frame_token.size() && frame_token[i] == '#')
      return parse_failure(ParseError::fd_frame, frame_column + i);
    if (i < frame_token.size() && (frame_token[i] == 'R' || frame_token[i] == 'r'))
      return parse_failure(ParseError::remote_frame, frame_column + i);
    while (i < frame_token.size()) {
      if (frame_token[i] == '.') {  // cansend accepts "11.22.33" for readability
        ++i;
        continue;
      }
      const int hi = detail::hex_value(frame_token[i]);
      const int lo = i + 1 < frame_token.size() ? detail::hex_value(frame_token[i + 1]) : -1;
      if (hi < 0 || lo < 0) return parse_failure(ParseError::bad_data, frame_column + i);
      if (frame.dlc == 8) return parse_failure(ParseError::too_many_bytes, frame_column + i);
      frame.data[frame.dlc++] = static_cast<std::uint8_t>(hi << 4 | lo);
      i += 2;
    }
  } else {
    // Default form: id, "[n]", then n bytes separated by spaces.
    std::uint32_t id = 0;
    if (!detail::parse_hex_id(frame_token, id)) return parse_failure(ParseError::bad_id, frame_column);
    if (frame_token.size() == 8) return parse_failure(ParseError::extended_id, frame_column);
    if (id > max_standard_id) return parse_failure(ParseError::bad_id, frame_column);
    frame.id = id;
    in.skip_spaces();
    const std::size_t dlc_column = in.pos;
    const std::string_view dlc_text = in.token();
    if (dlc_text.size() < 3 || dlc_text.size() > 4 || dlc_text.front() != '[' || dlc_text.back() != ']')
      return parse_failure(ParseError::bad_dlc, dlc_column);
    unsigned dlc = 0;
    for (std::size_t k = 1; k + 1 < dlc_text.size(); ++k) {
      if (dlc_text[k] < '0' || dlc_text[k] > '9') return parse_failure(ParseError::bad_dlc, dlc_column);
      dlc = dlc * 10 + static_cast<unsigned>(dlc_text[k] - '0');
    }
    if (dlc > 8) return parse_failure(ParseError::bad_dlc, dlc_column);
    in.skip_spaces();
    if (in.line.substr(in.pos, 6) == "remote") return parse_failure(ParseError::remote_frame, in.pos);
    while (!in.done() && in.peek() != '\'') {  // candump -a appends the bytes as 'ascii'
      const std::size_t byte_column = in.pos;
      const std::string_view byte_text = in.token();
      const int hi = byte_text.size() == 2 ? detail::hex_value(byte_text[0]) : -1;
      const int lo = byte_text.size() == 2 ? detail::hex_value(byte_text[1]) : -1;
      if (hi < 0 || lo < 0) return parse_failure(ParseError::bad_data, byte_column);
      if (frame.dlc == dlc) return parse_failure(ParseError::dlc_mismatch, byte_column);
      frame.data[frame.dlc++] = static_cast<std::uint8_t>(hi << 4 | lo);
      in.skip_spaces();
    }
    if (frame.dlc != dlc) return parse_failure(ParseError::dlc_mismatch, in.pos);
    return parsed;
  }

  in.skip_spaces();
  if (!in.done()) return parse_failure(ParseError::trailing_characters, in.pos);
  return parsed;
}

}  // namespace serpentine::canopen
