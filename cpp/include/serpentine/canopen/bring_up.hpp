#pragma once
// What the bring-up is told about each drive (its PDO layout, its object dictionary) and what it
// reports back that is not a fault (docs/design.md §9): an optional object skipped because the drive
// lacks it, the error register and error code it found, where it put its heartbeat consumer
// entry. Notes go to the controller's observer and into the run's log in words.

#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/pdo_config.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::canopen {

/// One drive of the bus as the bring-up sees it. Nodes without one get the default layout and
/// are probed by SDO.
struct DriveSetup {
  std::uint8_t node = 0;
  PdoLayout pdo;
  DriveObjects objects;  ///< from its EDS / DCF; not `known`: probe by SDO
};

/// The layout with PDO numbers whose parameters the drive's EDS lists in full (communication
/// sub 1 and 2, mapping sub 0..2): `preferred`'s own numbers when they fit, else the lowest that
/// do (a drive whose RPDO1 / TPDO1 map holds one object only, say). Unchanged without an EDS or
/// when none fits (the controller then refuses, naming the object).
inline PdoLayout fit_pdo_layout(const PdoLayout& preferred, const DriveObjects& objects) noexcept {
  if (!objects.known) return preferred;
  const auto fits = [&](std::uint16_t communication, std::uint16_t mapping) {
    return objects.find(communication, 1) && objects.find(communication, 2) && objects.find(mapping, 0) &&
           objects.find(mapping, 1) && objects.find(mapping, 2);
  };
  PdoLayout layout = preferred;
  const auto pick = [&](std::uint8_t& number, std::uint16_t communication, std::uint16_t mapping) {
    if (fits(static_cast<std::uint16_t>(communication + number - 1),
             static_cast<std::uint16_t>(mapping + number - 1)))
      return;
    for (std::uint8_t n = 1; n <= 4; ++n)
      if (fits(static_cast<std::uint16_t>(communication + n - 1),
               static_cast<std::uint16_t>(mapping + n - 1))) {
        number = n;
        return;
      }
  };
  pick(layout.rpdo, pdo::rpdo_communication, pdo::rpdo_mapping);
  pick(layout.tpdo, pdo::tpdo_communication, pdo::tpdo_mapping);
  return layout;
}

enum class NoteKind : std::uint8_t {
  skipped,          ///< an optional object the drive lacks (its EDS, or abort `code`)
  read_only,        ///< an optional object its EDS lists as read-only: not written
  error_register,   ///< 0x1001 read: `value`
  error_code,       ///< 0x603F read: `value`
  consumer_entry,   ///< our heartbeat consumer entry went to 0x1016:`sub`
  consumer_full,    ///< 0x1016 has no free sub-index: the drive does not watch our heartbeat
  pdo_configured,   ///< the PDO at `index` was written and read back (COB-ID `value`, type `code`)
  modes_unchecked,  ///< 0x6502 absent: profile position support not confirmed before 0x6060
  no_csp,  ///< continuous asked for, 0x6502 (`value`) lacks bit 7: the run falls back to profile position
};

struct DriveNote {
  NoteKind kind = NoteKind::skipped;
  int axis = -1;
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;
  std::uint32_t code = 0;  ///< the abort code of a skip (0: from the EDS), a transmission type
  std::int64_t time_ns = 0;
};

/// What a bring-up on a healthy drive always says (a PDO written, our consumer entry, a zero
/// error register): logged, not shown to a person by default.
constexpr bool note_is_routine(const DriveNote& note) noexcept {
  return note.kind == NoteKind::pdo_configured || note.kind == NoteKind::consumer_entry ||
         ((note.kind == NoteKind::error_register || note.kind == NoteKind::error_code) && note.value == 0);
}

/// The error register 0x1001 in words: the bits that are set ("generic, current"), or "none".
inline std::size_t error_register_text(std::uint8_t reg, char* out, std::size_t size) noexcept {
  static constexpr const char* bits[8] = {"generic",       "current",        "voltage",  "temperature",
                                          "communication", "device profile", "reserved", "manufacturer"};
  std::size_t n = 0;
  if (size == 0) return 0;
  out[0] = '\0';
  for (int b = 0; b < 8; ++b) {
    if (!(reg & (1u << b))) continue;
    const int w = std::snprintf(out + n, size - n, "%s%s", n ? ", " : "", bits[b]);
    if (w < 0 || static_cast<std::size_t>(w) >= size - n) return size - 1;
    n += static_cast<std::size_t>(w);
  }
  if (n == 0) n = static_cast<std::size_t>(std::snprintf(out, size, "none"));
  return n;
}

/// The note in words into `out` (always terminated); returns the length written.
inline std::size_t describe_note(const DriveNote& note, char* out, std::size_t size) noexcept {
  if (size == 0) return 0;
  char who[32];
  std::snprintf(who, sizeof who, "node %u (axis %d)", note.node, note.axis);
  const char* name = object_name(note.index);
  const char* pdo_name = pdo_object_name(note.index);
  if (!*name && pdo_name) name = pdo_name;
  char what[80];
  std::snprintf(what, sizeof what, "0x%04X:%02X%s%s%s", note.index, note.sub, *name ? " (" : "", name,
                *name ? ")" : "");
  int n = 0;
  switch (note.kind) {
    case NoteKind::skipped:
      if (note.code == 0)
        n = std::snprintf(out, size, "%s has no %s (not in its EDS): skipped", who, what);
      else
        n = std::snprintf(out, size, "%s has no %s (%s): skipped", who, what, sdo_abort_message(note.code));
      break;
    case NoteKind::read_only:
      n = std::snprintf(out, size, "%s: %s is read-only in its EDS: not written", who, what);
      break;
    case NoteKind::error_register: {
      char bits[96];
      error_register_text(static_cast<std::uint8_t>(note.value), bits, sizeof bits);
      n = std::snprintf(out, size, "%s error register 0x1001 = 0x%02X (%s)", who, note.value, bits);
      break;
    }
    case NoteKind::error_code:
      n = std::snprintf(out, size, "%s error code 0x603F = 0x%04X (%s)", who, note.value,
                        note.value ? emcy_code_message(static_cast<std::uint16_t>(note.value)) : "no error");
      break;
    case NoteKind::consumer_entry:
      n = std::snprintf(out, size, "%s watches our heartbeat in 0x1016:%02X (0x%08X)", who, note.sub,
                        note.value);
      break;
    case NoteKind::consumer_full:
      n = std::snprintf(
          out, size, "%s: every 0x1016 sub-index (%u) watches another node: it does not watch our heartbeat",
          who, note.value);
      break;
    case NoteKind::pdo_configured:
      n = std::snprintf(out, size, "%s %s configured and read back: COB-ID 0x%03X, transmission type %u", who,
                        pdo_name ? pdo_name : "PDO", note.value, note.code);
      break;
    case NoteKind::modes_unchecked:
      n = std::snprintf(out, size, "%s has no 0x6502 (supported drive modes): profile position not confirmed",
                        who);
      break;
    case NoteKind::no_csp:
      if (note.code)  // 0x6502 absent or unreadable: CSP cannot be confirmed
        n = std::snprintf(out, size,
                          "%s has no 0x6502 (supported drive modes) to confirm cyclic synchronous position: "
                          "the whole run falls back to profile position (stop-and-go)",
                          who);
      else
        n = std::snprintf(out, size,
                          "%s: 0x6502 (supported drive modes) = 0x%08X lacks cyclic synchronous position "
                          "(bit 7): the whole run falls back to profile position (stop-and-go)",
                          who, note.value);
      break;
  }
  if (n < 0) n = 0;
  return static_cast<std::size_t>(n) < size ? static_cast<std::size_t>(n) : size - 1;
}

}  // namespace serpentine::canopen
