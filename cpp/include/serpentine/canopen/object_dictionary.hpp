#pragma once
// What a drive has: the objects of its object dictionary as its EDS or DCF (CiA 306) lists them,
// and which of them a bring-up needs (docs/design.md §9). A drive described by an EDS gets only
// writes to objects it has; an optional object it lacks is skipped (and the skip reported), a
// required one it lacks refuses the run before anything is sent. Without an EDS the bring-up
// finds out by SDO: a required object is uploaded first, an optional one that answers abort
// 0x06020000 / 0x06090011 is skipped.
//
// The EDS reader is a small INI reader: sections [XXXX] (an object, hex index) and [XXXXsubY]
// (a sub-index, hex), keys ObjectType (0x7 VAR, 0x8 ARRAY, 0x9 RECORD), AccessType (ro, wo, rw,
// rwr, rww, const), SubNumber and CompactSubObj. Everything else (data types, defaults, the
// [DeviceInfo] section) is not needed here and is ignored.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace serpentine::canopen {

enum class ObjectAccessType : std::uint8_t { read_only, write_only, read_write, constant };

struct DictionaryEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  ObjectAccessType access = ObjectAccessType::read_write;
  bool writable() const noexcept {
    return access == ObjectAccessType::read_write || access == ObjectAccessType::write_only;
  }
};

/// The objects of one drive, from its EDS / DCF. Empty and not `known`: no EDS, find out by SDO.
struct DriveObjects {
  bool known = false;
  std::string source;                    ///< the file, for messages
  std::vector<DictionaryEntry> entries;  ///< sorted by (index, sub)

  const DictionaryEntry* find(std::uint16_t index, std::uint8_t sub) const noexcept {
    const auto it =
        std::lower_bound(entries.begin(), entries.end(), std::make_pair(index, sub),
                         [](const DictionaryEntry& e, const std::pair<std::uint16_t, std::uint8_t>& k) {
                           return e.index < k.first || (e.index == k.first && e.sub < k.second);
                         });
    return it != entries.end() && it->index == index && it->sub == sub ? &*it : nullptr;
  }
  /// Without an EDS everything may exist (the drive answers).
  bool has(std::uint16_t index, std::uint8_t sub) const noexcept { return !known || find(index, sub); }
  bool has_index(std::uint16_t index) const noexcept {
    if (!known) return true;
    for (const DictionaryEntry& e : entries)
      if (e.index == index) return true;
    return false;
  }
};

/// The objects the controller cannot do without: without one of them a drive cannot run a plan.
inline constexpr std::uint16_t required_objects[] = {0x1000, 0x1017, 0x6040, 0x6041, 0x6060, 0x6064, 0x607A};

/// What an object is, in words (the objects a bring-up touches), or "".
inline const char* object_name(std::uint16_t index) noexcept {
  switch (index) {
    case 0x1000:
      return "device type";
    case 0x1001:
      return "error register";
    case 0x1016:
      return "consumer heartbeat time";
    case 0x1017:
      return "producer heartbeat time";
    case 0x1018:
      return "identity";
    case 0x603F:
      return "error code";
    case 0x6007:
      return "abort connection option code";
    case 0x6040:
      return "controlword";
    case 0x6041:
      return "statusword";
    case 0x605A:
      return "quick stop option code";
    case 0x6060:
      return "modes of operation";
    case 0x6061:
      return "modes of operation display";
    case 0x6064:
      return "position actual value";
    case 0x6067:
      return "position window";
    case 0x606C:
      return "velocity actual value";
    case 0x607A:
      return "target position";
    case 0x607D:
      return "software position limit";
    case 0x607F:
      return "max profile velocity";
    case 0x6081:
      return "profile velocity";
    case 0x6083:
      return "profile acceleration";
    case 0x6084:
      return "profile deceleration";
    case 0x6085:
      return "quick stop deceleration";
    case 0x6502:
      return "supported drive modes";
    default:
      return "";
  }
}

namespace detail {

inline std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

inline bool equals_nocase(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// Hex digits only ("1A00", "sub" parts), or a 0x / decimal number for values.
inline bool parse_hex(std::string_view s, std::uint32_t& out) noexcept {
  if (s.empty() || s.size() > 8) return false;
  out = 0;
  for (const char c : s) {
    int d = c >= '0' && c <= '9'   ? c - '0'
            : c >= 'a' && c <= 'f' ? c - 'a' + 10
            : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                   : -1;
    if (d < 0) return false;
    out = out << 4 | static_cast<std::uint32_t>(d);
  }
  return true;
}
inline bool parse_number(std::string_view s, std::uint32_t& out) noexcept {
  s = trim(s);
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) return parse_hex(s.substr(2), out);
  if (s.empty() || s.size() > 9) return false;
  out = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + static_cast<std::uint32_t>(c - '0');
  }
  return true;
}

}  // namespace detail

/// The objects of an EDS / DCF text. Throws std::invalid_argument naming the line for a section
/// or key it cannot read; `source` names the file in that message and in the result.
inline DriveObjects parse_eds(std::string_view text, const std::string& source = "EDS") {
  struct Section {
    std::uint16_t index = 0;
    int sub = -1;  // -1: the object itself
    std::uint32_t object_type = 0x7;
    bool have_access = false;
    ObjectAccessType access = ObjectAccessType::read_write;
    std::uint32_t compact = 0;
  };
  std::vector<Section> sections;
  bool in_object = false;
  std::size_t line_number = 0;
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(source + ":" + std::to_string(line_number) + ": " + why);
  };
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = detail::trim(text.substr(0, end));
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    ++line_number;
    if (line.empty() || line.front() == ';' || line.front() == '#') continue;
    if (line.front() == '[') {
      if (line.back() != ']') fail("expected a section header [NAME]");
      const std::string_view name = detail::trim(line.substr(1, line.size() - 2));
      std::uint32_t index = 0, sub = 0;
      const std::size_t s = name.size() > 4 ? name.find_first_of("sS", 4) : std::string_view::npos;
      in_object = false;
      if (name.size() == 4 && detail::parse_hex(name, index)) {
        sections.push_back({static_cast<std::uint16_t>(index), -1});
        in_object = true;
      } else if (s == 4 && name.size() > 7 && detail::equals_nocase(name.substr(4, 3), "sub") &&
                 detail::parse_hex(name.substr(0, 4), index)) {
        if (!detail::parse_hex(name.substr(7), sub) || sub > 0xFF)
          fail("expected a sub-index 0..FF in [" + std::string(name) + "]");
        sections.push_back({static_cast<std::uint16_t>(index), static_cast<int>(sub)});
        in_object = true;
      }
      continue;  // [FileInfo], [DeviceInfo], [XXXXValue], [XXXXName], ...: not objects
    }
    if (!in_object) continue;
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) fail("expected KEY=VALUE");
    const std::string_view key = detail::trim(line.substr(0, eq)), value = detail::trim(line.substr(eq + 1));
    Section& section = sections.back();
    if (detail::equals_nocase(key, "ObjectType")) {
      if (!value.empty() && !detail::parse_number(value, section.object_type))
        fail("ObjectType: expected a number, got '" + std::string(value) + "'");
    } else if (detail::equals_nocase(key, "AccessType")) {
      section.have_access = true;
      if (detail::equals_nocase(value, "ro"))
        section.access = ObjectAccessType::read_only;
      else if (detail::equals_nocase(value, "wo"))
        section.access = ObjectAccessType::write_only;
      else if (detail::equals_nocase(value, "rw") || detail::equals_nocase(value, "rwr") ||
               detail::equals_nocase(value, "rww"))
        section.access = ObjectAccessType::read_write;
      else if (detail::equals_nocase(value, "const"))
        section.access = ObjectAccessType::constant;
      else
        fail("AccessType: expected ro, wo, rw, rwr, rww or const, got '" + std::string(value) + "'");
    } else if (detail::equals_nocase(key, "CompactSubObj")) {
      if (!detail::parse_number(value, section.compact) || section.compact > 0xFE)
        fail("CompactSubObj: expected 0..254, got '" + std::string(value) + "'");
    }
  }
  DriveObjects objects;
  objects.known = true;
  objects.source = source;
  for (const Section& s : sections) {
    if (s.sub >= 0) {
      objects.entries.push_back({s.index, static_cast<std::uint8_t>(s.sub), s.access});
    } else if (s.object_type == 0x7 || s.object_type == 0x2) {  // VAR (or DOMAIN): sub 0 itself
      objects.entries.push_back({s.index, 0, s.access});
    } else if (s.compact > 0) {  // a compact array: sub 0 the count, 1..N with the object's access
      objects.entries.push_back({s.index, 0, ObjectAccessType::read_only});
      for (std::uint32_t k = 1; k <= s.compact; ++k)
        objects.entries.push_back({s.index, static_cast<std::uint8_t>(k), s.access});
    }
  }
  std::sort(objects.entries.begin(), objects.entries.end(),
            [](const DictionaryEntry& a, const DictionaryEntry& b) {
              return a.index < b.index || (a.index == b.index && a.sub < b.sub);
            });
  objects.entries.erase(std::unique(objects.entries.begin(), objects.entries.end(),
                                    [](const DictionaryEntry& a, const DictionaryEntry& b) {
                                      return a.index == b.index && a.sub == b.sub;
                                    }),
                        objects.entries.end());
  return objects;
}

}  // namespace serpentine::canopen
