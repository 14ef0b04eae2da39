#pragma once
// Sans-IO codec of an AS5048A (14-bit magnetic angle encoder) SPI daisy chain, docs/design.md §12.
// Bytes in, words and joint angles out: no transport, no exceptions, no allocation on the
// per-sample path, so the same code serves the real-time loop, the tests and the bindings.
//
// Wire facts (datasheet): SPI mode 1 (CPOL = 0, CPHA = 1), 16-bit frames MSB first.
//   command:  bit 15 even parity over bits 14..0, bit 14 R/W (1 = read), bits 13..0 address
//   response: bit 15 even parity over bits 14..0, bit 14 error flag,   bits 13..0 data
// so every valid word, sent or received, has an even number of ones. A response belongs to the
// command of the *previous* chip-select window: a fresh angle takes two windows.
//
// Chain-order convention (used by every function here and by simulated_chain.hpp):
//   device 0 is the first chip of the chain, the one whose SDI is wired to the master's MOSI;
//   device D-1 is the last chip, whose SDO is wired to the master's MISO.
// The chain is one D x 16-bit shift register, so in a window of D words
//   MOSI word k (k-th word the master sends)   ends up in device D-1-k, and
//   MISO word k (k-th word the master receives) comes from device D-1-k:
// the first word sent goes to the last device and the first word received comes from the last
// device. `chain_slot` is the single place that encodes this.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "serpentine/types.hpp"

namespace serpentine::encoders {

// ---------------------------------------------------------------------------------------------
// Constants

inline constexpr int spi_mode = 1;  ///< CPOL = 0, CPHA = 1
inline constexpr std::uint32_t spi_max_clock_hz = 10'000'000;
inline constexpr std::size_t bytes_per_word = 2;
inline constexpr std::size_t default_chain_devices = 12;  ///< 2 per joint, 6 joints
inline constexpr std::uint16_t counts_per_revolution = 16384;
inline constexpr std::uint16_t data_mask = 0x3FFF;
inline constexpr std::uint16_t read_bit = 0x4000;
inline constexpr std::uint16_t error_flag_bit = 0x4000;
inline constexpr std::uint16_t parity_bit = 0x8000;
/// Exactly pi / 8192: a power-of-two scaling of pi, so whole counts convert without rounding.
inline constexpr double radians_per_count = 3.14159265358979323846 / 8192.0;

/// Register addresses (bits 13..0 of a command).
namespace address {
inline constexpr std::uint16_t nop = 0x0000;
inline constexpr std::uint16_t clear_error_flag = 0x0001;  ///< error register; reading clears it
inline constexpr std::uint16_t programming_control = 0x0003;
inline constexpr std::uint16_t otp_zero_position_high = 0x0016;  ///< zero position bits 13..6
inline constexpr std::uint16_t otp_zero_position_low = 0x0017;   ///< zero position bits 5..0
inline constexpr std::uint16_t diagnostics_agc = 0x3FFD;
inline constexpr std::uint16_t magnitude = 0x3FFE;
inline constexpr std::uint16_t angle = 0x3FFF;
}  // namespace address

/// Bits of the error register (address 0x0001).
namespace error_bits {
inline constexpr std::uint16_t framing_error = 1u << 0;
inline constexpr std::uint16_t command_invalid = 1u << 1;
inline constexpr std::uint16_t parity_error = 1u << 2;
}  // namespace error_bits

constexpr double counts_to_radians(double counts) noexcept { return counts * radians_per_count; }
constexpr double radians_to_counts(double radians) noexcept { return radians / radians_per_count; }

// ---------------------------------------------------------------------------------------------
// Parity and words

/// True when `word` has an odd number of ones.
constexpr bool odd_parity(std::uint16_t word) noexcept {
  bool odd = false;
  for (; word != 0; word &= static_cast<std::uint16_t>(word - 1)) odd = !odd;
  return odd;
}

/// True when the 16-bit word, parity bit included, has an even number of ones (a valid word).
constexpr bool has_even_parity(std::uint16_t word) noexcept { return !odd_parity(word); }

/// Sets bit 15 so that the whole word has even parity (bit 15 of the input is ignored).
constexpr std::uint16_t with_parity(std::uint16_t word) noexcept {
  const auto low = static_cast<std::uint16_t>(word & 0x7FFF);
  return odd_parity(low) ? static_cast<std::uint16_t>(low | parity_bit) : low;
}

/// Command frame that reads register `addr`.
constexpr std::uint16_t read_command(std::uint16_t addr) noexcept {
  return with_parity(static_cast<std::uint16_t>(read_bit | (addr & data_mask)));
}

/// Command frame that writes register `addr`; the value follows in the next window as a
/// `data_frame`.
constexpr std::uint16_t write_command(std::uint16_t addr) noexcept {
  return with_parity(static_cast<std::uint16_t>(addr & data_mask));
}

/// Data frame of a write (bit 14 is 0).
constexpr std::uint16_t data_frame(std::uint16_t value) noexcept {
  return with_parity(static_cast<std::uint16_t>(value & data_mask));
}

/// Response frame as a chip forms it; the simulated chain and the tests use this.
constexpr std::uint16_t response_word(std::uint16_t data, bool error_flag) noexcept {
  return with_parity(static_cast<std::uint16_t>((data & data_mask) | (error_flag ? error_flag_bit : 0)));
}

/// The command words the host uses.
namespace command {
inline constexpr std::uint16_t read_angle = read_command(address::angle);                   // 0xFFFF
inline constexpr std::uint16_t clear_error_flag = read_command(address::clear_error_flag);  // 0x4001
// The diagnostics register is at *address* 0x3FFD; its read command carries the read bit and
// is 0x7FFD. The bare word 0x3FFD has odd parity and a chip answers it with a parity error.
inline constexpr std::uint16_t read_diagnostics = read_command(address::diagnostics_agc);  // 0x7FFD
inline constexpr std::uint16_t read_magnitude = read_command(address::magnitude);          // 0x7FFE
/// The all-zero word: a chip treats it as no operation and answers 0 in the next window.
inline constexpr std::uint16_t nop = 0x0000;
}  // namespace command

static_assert(command::read_angle == 0xFFFF);
static_assert(command::clear_error_flag == 0x4001);
static_assert(command::read_diagnostics == 0x7FFD);
static_assert(has_even_parity(command::nop));

/// One response word taken apart.
struct Response {
  std::uint16_t word = 0;
  bool parity_ok = true;    ///< false: the word was corrupted on the wire, ignore the rest
  bool error_flag = false;  ///< an error in an earlier host transmission is latched in the chip
  std::uint16_t data = 0;   ///< bits 13..0: angle counts, register content, ...
};

constexpr Response decode_response(std::uint16_t word) noexcept {
  return Response{word, has_even_parity(word), (word & error_flag_bit) != 0,
                  static_cast<std::uint16_t>(word & data_mask)};
}

/// Content of the error register (address 0x0001).
struct ErrorRegister {
  bool framing_error = false;    ///< the clock count of a window was not a multiple of 16
  bool command_invalid = false;  ///< unknown address or a write to a read-only register
  bool parity_error = false;     ///< a command or data frame with odd parity
  bool any() const noexcept { return framing_error || command_invalid || parity_error; }
};

constexpr ErrorRegister decode_error_register(std::uint16_t data) noexcept {
  return ErrorRegister{(data & error_bits::framing_error) != 0, (data & error_bits::command_invalid) != 0,
                       (data & error_bits::parity_error) != 0};
}

/// Content of the diagnostics + AGC register (address 0x3FFD).
struct Diagnostics {
  std::uint8_t agc = 0;                       ///< automatic gain control: 0 = strong field, 255 = weak field
  bool offset_compensation_finished = false;  ///< OCF: the chip has finished its start-up
  bool cordic_overflow = false;               ///< COF: the angle of this sample is invalid
  bool comp_low = false;                      ///< field too strong (magnet too close)
  bool comp_high = false;                     ///< field too weak (magnet too far or missing)
  /// The angle can be trusted only once started and with the field in range.
  bool magnetic_field_ok() const noexcept {
    return offset_compensation_finished && !cordic_overflow && !comp_low && !comp_high;
  }
};

constexpr Diagnostics decode_diagnostics(std::uint16_t data) noexcept {
  return Diagnostics{static_cast<std::uint8_t>(data & 0xFF), (data & (1u << 8)) != 0, (data & (1u << 9)) != 0,
                     (data & (1u << 10)) != 0, (data & (1u << 11)) != 0};
}

constexpr std::uint16_t encode_diagnostics(const Diagnostics& d) noexcept {
  return static_cast<std::uint16_t>(d.agc | (d.offset_compensation_finished ? 1u << 8 : 0u) |
                                    (d.cordic_overflow ? 1u << 9 : 0u) | (d.comp_low ? 1u << 10 : 0u) |
                                    (d.comp_high ? 1u << 11 : 0u));
}

// ---------------------------------------------------------------------------------------------
// Chain windows: bytes <-> per-device words

/// Bytes of one chip-select window of a chain of `devices` chips.
constexpr std::size_t chain_bytes(std::size_t devices) noexcept { return bytes_per_word * devices; }

/// Position (in words) of device `device`'s word in a window, for MOSI and MISO alike.
constexpr std::size_t chain_slot(std::size_t device, std::size_t devices) noexcept {
  return devices - 1 - device;
}

/// The word of `device` in a window of `devices` words (MSB first).
inline std::uint16_t chain_word(const std::uint8_t* window, std::size_t devices,
                                std::size_t device) noexcept {
  const std::uint8_t* p = window + bytes_per_word * chain_slot(device, devices);
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

/// Places `word` as device `device`'s word in a window of `devices` words.
inline void put_chain_word(std::uint8_t* window, std::size_t devices, std::size_t device,
                           std::uint16_t word) noexcept {
  std::uint8_t* p = window + bytes_per_word * chain_slot(device, devices);
  p[0] = static_cast<std::uint8_t>(word >> 8);
  p[1] = static_cast<std::uint8_t>(word & 0xFF);
}

/// MOSI bytes that send the same command to every device. Returns the bytes written, or 0 if
/// `capacity` is below `chain_bytes(devices)`.
inline std::size_t write_chain_command(std::uint16_t cmd, std::size_t devices, std::uint8_t* mosi,
                                       std::size_t capacity) noexcept {
  if (capacity < chain_bytes(devices)) return 0;
  for (std::size_t d = 0; d < devices; ++d) put_chain_word(mosi, devices, d, cmd);
  return chain_bytes(devices);
}

/// MOSI bytes that send `commands[d]` to device d. Returns the bytes written, or 0 if
/// `capacity` is below `chain_bytes(devices)`.
inline std::size_t write_chain_commands(const std::uint16_t* commands, std::size_t devices,
                                        std::uint8_t* mosi, std::size_t capacity) noexcept {
  if (capacity < chain_bytes(devices)) return 0;
  for (std::size_t d = 0; d < devices; ++d) put_chain_word(mosi, devices, d, commands[d]);
  return chain_bytes(devices);
}

/// Splits the MISO bytes of one window into `words[d]` = response of device d. False (and
/// `words` untouched) unless `n == chain_bytes(devices)`.
inline bool read_chain_words(const std::uint8_t* miso, std::size_t n, std::size_t devices,
                             std::uint16_t* words) noexcept {
  if (n != chain_bytes(devices)) return false;
  for (std::size_t d = 0; d < devices; ++d) words[d] = chain_word(miso, devices, d);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Status of a window

/// Why a window was rejected, in the order the checks run.
enum class ChainFault : std::uint8_t {
  none = 0,
  wrong_length,      ///< the window does not carry exactly 2 bytes per device
  wrong_shape,       ///< the caller's angle matrices do not have one row per joint
  miso_stuck_low,    ///< every byte 0x00: MISO held low (or no chain powered)
  miso_stuck_high,   ///< every byte 0xFF: MISO floating high (or disconnected)
  bad_parity,        ///< a response word with odd parity: corrupted on the wire
  error_flag,        ///< a chip latched an error from an earlier host transmission
  implausible_jump,  ///< an angle moved further in one sample than the joint can
};

inline const char* fault_name(ChainFault fault) noexcept {
  switch (fault) {
    case ChainFault::none:
      return "none";
    case ChainFault::wrong_length:
      return "wrong length";
    case ChainFault::wrong_shape:
      return "wrong shape";
    case ChainFault::miso_stuck_low:
      return "MISO stuck low (all-zero chain)";
    case ChainFault::miso_stuck_high:
      return "MISO stuck high (all-one chain)";
    case ChainFault::bad_parity:
      return "bad parity";
    case ChainFault::error_flag:
      return "error flag raised";
    case ChainFault::implausible_jump:
      return "implausible jump";
  }
  return "?";
}

/// Outcome of checking or decoding one window. Only the fields of `fault` are meaningful.
struct ChainStatus {
  ChainFault fault = ChainFault::none;
  int device = -1;           ///< first device at fault (chain order); -1 for a whole-window fault
  int devices_at_fault = 0;  ///< bad_parity / error_flag / implausible_jump: how many devices
  std::uint16_t word = 0;    ///< raw response word of `device`
  std::size_t expected = 0;  ///< wrong_length: bytes; wrong_shape: rows
  std::size_t received = 0;  ///< wrong_length: bytes; wrong_shape: rows
  int joint = -1;            ///< implausible_jump: row of the angles the device measures
  Axis axis = Axis::yaw;     ///< implausible_jump: column (yaw or pitch)
  double from = 0.0;         ///< implausible_jump: previous angle, rad
  double to = 0.0;           ///< implausible_jump: rejected angle, rad
  double limit = 0.0;        ///< implausible_jump: allowed change per sample, rad

  bool ok() const noexcept { return fault == ChainFault::none; }
};

/// The status in words, for logs. Writes at most `capacity` bytes (NUL included) and returns
/// the length the full text has, like snprintf; allocation-free, so safe in the loop.
inline std::size_t describe(const ChainStatus& s, char* buffer, std::size_t capacity) noexcept {
  int n = 0;
  switch (s.fault) {
    case ChainFault::none:
      n = std::snprintf(buffer, capacity, "ok");
      break;
    case ChainFault::wrong_length:
      n = std::snprintf(buffer, capacity, "wrong length: expected %zu bytes, got %zu", s.expected,
                        s.received);
      break;
    case ChainFault::wrong_shape:
      n = std::snprintf(buffer, capacity, "wrong shape: expected %zu rows of angles, got %zu", s.expected,
                        s.received);
      break;
    case ChainFault::miso_stuck_low:
    case ChainFault::miso_stuck_high:
      n = std::snprintf(buffer, capacity, "%s", fault_name(s.fault));
      break;
    case ChainFault::bad_parity:
    case ChainFault::error_flag:
      n = std::snprintf(buffer, capacity, "%s: device %d, word 0x%04X (%d device%s at fault)",
                        fault_name(s.fault), s.device, static_cast<unsigned>(s.word), s.devices_at_fault,
                        s.devices_at_fault == 1 ? "" : "s");
      break;
    case ChainFault::implausible_jump:
      n = std::snprintf(buffer, capacity,
                        "implausible jump: device %d (joint row %d %s), word 0x%04X, from %.6f rad to %.6f "
                        "rad, limit %.6f rad per sample (%d device%s at fault)",
                        s.device, s.joint, axis_name(s.axis), static_cast<unsigned>(s.word), s.from, s.to,
                        s.limit, s.devices_at_fault, s.devices_at_fault == 1 ? "" : "s");
      break;
  }
  return n < 0 ? 0 : static_cast<std::size_t>(n);
}

inline std::string describe(const ChainStatus& s) {
  char text[256];
  const std::size_t n = describe(s, text, sizeof text);
  return std::string(text, n < sizeof text ? n : sizeof text - 1);
}

/// Checks one MISO window of `devices` response words: length, stuck MISO, parity, error flags.
/// A device with bad parity is reported before any error flag, since its flag bit is not to be
/// trusted. Note that a chain whose every chip truly reads angle 0 without error is
/// indistinguishable from MISO stuck low and is rejected as such (zero offsets make this a
/// non-issue in practice).
inline ChainStatus check_chain_window(const std::uint8_t* miso, std::size_t n, std::size_t devices) noexcept {
  ChainStatus s;
  if (n != chain_bytes(devices) || devices == 0) {
    s.fault = ChainFault::wrong_length;
    s.expected = chain_bytes(devices);
    s.received = n;
    return s;
  }
  bool all_low = true, all_high = true;
  for (std::size_t i = 0; i < n; ++i) {
    all_low = all_low && miso[i] == 0x00;
    all_high = all_high && miso[i] == 0xFF;
  }
  if (all_low || all_high) {
    s.fault = all_low ? ChainFault::miso_stuck_low : ChainFault::miso_stuck_high;
    return s;
  }
  int first_parity = -1, parity_count = 0, first_flag = -1, flag_count = 0;
  for (std::size_t d = 0; d < devices; ++d) {
    const Response r = decode_response(chain_word(miso, devices, d));
    if (!r.parity_ok) {
      if (parity_count++ == 0) first_parity = static_cast<int>(d);
    } else if (r.error_flag) {
      if (flag_count++ == 0) first_flag = static_cast<int>(d);
    }
  }
  if (parity_count > 0) {
    s.fault = ChainFault::bad_parity;
    s.device = first_parity;
    s.devices_at_fault = parity_count;
  } else if (flag_count > 0) {
    s.fault = ChainFault::error_flag;
    s.device = first_flag;
    s.devices_at_fault = flag_count;
  }
  if (s.device >= 0) s.word = chain_word(miso, devices, static_cast<std::size_t>(s.device));
  return s;
}

// ---------------------------------------------------------------------------------------------
// Chain decoder: window -> (N x 2) joint angles

/// Where one chip of the chain is mounted and how its counts become a joint angle.
struct EncoderChannel {
  int joint = 0;                  ///< row of the (N x 2) angles, 0-based
  Axis axis = Axis::yaw;          ///< column: yaw (alpha) or pitch (theta)
  int direction = +1;             ///< +1 or -1: sense of the counts relative to the joint angle
  std::uint16_t zero_offset = 0;  ///< counts the chip reads with the joint at zero
};

/// The chain as mounted on the arm: immutable once a decoder is built from it.
struct ChainLayout {
  int joints = 0;                        ///< N: rows of the angles
  std::vector<EncoderChannel> channels;  ///< one per device, chain order (device 0 first)
  /// Largest plausible change of any angle between two consecutive samples, rad; infinity
  /// disables the check. `counts_to_radians` converts a limit given in counts.
  double max_jump = std::numeric_limits<double>::infinity();

  std::size_t devices() const noexcept { return channels.size(); }

  /// 2 devices per joint, device 2j measuring joint j's yaw and 2j+1 its pitch, no offsets,
  /// direction +1: the prototype's wiring when the chain starts at the base.
  static ChainLayout interleaved(int joints) {
    ChainLayout layout;
    layout.joints = joints;
    for (int j = 0; j < joints; ++j) {
      layout.channels.push_back(EncoderChannel{j, Axis::yaw, +1, 0});
      layout.channels.push_back(EncoderChannel{j, Axis::pitch, +1, 0});
    }
    return layout;
  }
};

/// Empty when the layout is consistent, else what is wrong: field, value and what is allowed.
/// Every (joint, axis) slot must be measured by exactly one device, so that a decoded sample
/// sets every angle.
inline std::string validation_error(const ChainLayout& layout) {
  std::ostringstream out;
  if (layout.joints < 1) {
    out << "joints = " << layout.joints << ": expected >= 1";
    return out.str();
  }
  const std::size_t slots = 2 * static_cast<std::size_t>(layout.joints);
  if (layout.devices() != slots) {
    out << "channels: expected " << slots << " devices (2 per joint), got " << layout.devices();
    return out.str();
  }
  std::vector<int> owner(slots, -1);
  for (std::size_t d = 0; d < layout.devices(); ++d) {
    const EncoderChannel& c = layout.channels[d];
    if (c.joint < 0 || c.joint >= layout.joints) {
      out << "channels[" << d << "].joint = " << c.joint << ": expected 0.." << layout.joints - 1;
    } else if (c.axis != Axis::yaw && c.axis != Axis::pitch) {
      out << "channels[" << d << "].axis = " << axis_name(c.axis) << ": expected yaw or pitch";
    } else if (c.direction != 1 && c.direction != -1) {
      out << "channels[" << d << "].direction = " << c.direction << ": expected +1 or -1";
    } else if (c.zero_offset >= counts_per_revolution) {
      out << "channels[" << d << "].zero_offset = " << c.zero_offset << ": expected 0.."
          << counts_per_revolution - 1;
    } else {
      int& slot = owner[2 * static_cast<std::size_t>(c.joint) + static_cast<std::size_t>(c.axis)];
      if (slot >= 0) {
        out << "channels[" << d << "]: joint " << c.joint << " " << axis_name(c.axis)
            << " is already measured by channels[" << slot << "]";
      } else {
        slot = static_cast<int>(d);
        continue;
      }
    }
    return out.str();
  }
  if (!(layout.max_jump > 0.0)) out << "max_jump = " << layout.max_jump << ": expected > 0 rad (or infinity)";
  return out.str();
}

/// Angle of a device's counts after its zero offset and direction, wrapped to (-pi, pi].
/// Integer arithmetic up to the last step, so whole counts come out exact.
constexpr double channel_angle(const EncoderChannel& c, std::uint16_t counts) noexcept {
  const int half = counts_per_revolution / 2;
  int relative = c.direction * (static_cast<int>(counts & data_mask) - static_cast<int>(c.zero_offset));
  relative %= static_cast<int>(counts_per_revolution);
  if (relative <= -half) relative += counts_per_revolution;
  if (relative > half) relative -= counts_per_revolution;
  return relative * radians_per_count;
}

/// Decodes the MISO bytes of the second window of a sample (the one whose responses answer the
/// read-angle commands) into joint angles. A pure function of its arguments: the layout is
/// fixed at construction, `decode` keeps no state, allocates nothing and throws nothing.
class ChainDecoder {
 public:
  /// Throws std::invalid_argument with `validation_error` if the layout is inconsistent;
  /// construction is meant to happen before the control loop.
  explicit ChainDecoder(ChainLayout layout) : layout_(std::move(layout)) {
    const std::string error = validation_error(layout_);
    if (!error.empty()) throw std::invalid_argument("ChainLayout: " + error);
  }

  const ChainLayout& layout() const noexcept { return layout_; }
  std::size_t devices() const noexcept { return layout_.devices(); }
  int joints() const noexcept { return layout_.joints; }
  std::size_t window_bytes() const noexcept { return chain_bytes(devices()); }

  /// Angles (joints x 2, rad, (-pi, pi]) from one window, without a jump check. `angles` is
  /// written only when the result is ok.
  ChainStatus decode(const std::uint8_t* miso, std::size_t n, Eigen::Ref<Angles> angles) const noexcept {
    return decode_impl(miso, n, nullptr, angles);
  }

  /// As above, and rejects a change from `previous` (the last accepted sample) larger than
  /// `layout().max_jump` on any angle, measured the short way round the circle. A NaN entry in
  /// `previous` means "unknown" and skips that angle's check. `previous` and `angles` may be
  /// the same matrix.
  ChainStatus decode(const std::uint8_t* miso, std::size_t n, AnglesRef previous,
                     Eigen::Ref<Angles> angles) const noexcept {
    return decode_impl(miso, n, &previous, angles);
  }

 private:
  ChainStatus decode_impl(const std::uint8_t* miso, std::size_t n, const AnglesRef* previous,
                          Eigen::Ref<Angles>& angles) const noexcept {
    ChainStatus s;
    const auto rows = static_cast<std::size_t>(layout_.joints);
    const auto bad_rows = [&](Eigen::Index got) { return static_cast<std::size_t>(got) != rows; };
    if (bad_rows(angles.rows()) || (previous != nullptr && bad_rows(previous->rows()))) {
      s.fault = ChainFault::wrong_shape;
      s.expected = rows;
      s.received = static_cast<std::size_t>(bad_rows(angles.rows()) ? angles.rows() : previous->rows());
      return s;
    }
    s = check_chain_window(miso, n, devices());
    if (!s.ok()) return s;

    // Every check passes before the first write, so a rejected window leaves `angles` as the
    // last good sample and `previous` may alias it.
    if (previous != nullptr && layout_.max_jump < std::numeric_limits<double>::infinity()) {
      // Slack of a millionth of a count, so a jump of exactly the limit is accepted despite
      // rounding in the caller's previous angles.
      const double limit = layout_.max_jump + 1e-6 * radians_per_count;
      constexpr double full_turn = counts_per_revolution * radians_per_count;  // 2 pi
      for (std::size_t d = 0; d < devices(); ++d) {
        const EncoderChannel& c = layout_.channels[d];
        const std::uint16_t word = chain_word(miso, devices(), d);
        const double from = (*previous)(c.joint, static_cast<int>(c.axis));
        const double to = channel_angle(c, word);
        const double change = std::remainder(to - from, full_turn);
        if (std::abs(change) > limit) {
          if (s.devices_at_fault++ == 0) {
            s.fault = ChainFault::implausible_jump;
            s.device = static_cast<int>(d);
            s.word = word;
            s.joint = c.joint;
            s.axis = c.axis;
            s.from = from;
            s.to = to;
            s.limit = layout_.max_jump;
          }
        }
      }
      if (!s.ok()) return s;
    }
    for (std::size_t d = 0; d < devices(); ++d) {
      const EncoderChannel& c = layout_.channels[d];
      angles(c.joint, static_cast<int>(c.axis)) = channel_angle(c, chain_word(miso, devices(), d));
    }
    return s;
  }

  ChainLayout layout_;
};

}  // namespace serpentine::encoders
