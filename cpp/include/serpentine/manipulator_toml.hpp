#pragma once
// The manipulator description file (TOML, docs/design.md §2): the loader, which reads it with
// toml++ and builds through the description's rules (manipulator_description.hpp), and the
// writer, whose file names every key with what it means, its unit and what it allows (the
// template `serpentine init` writes, and the manual of the format). Values are TOML; a number
// beyond an int64 or a double is refused by name like any other bad value, not as a syntax error.

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "serpentine/manipulator_description.hpp"

namespace serpentine {

namespace detail::description_toml {

// toml++ refuses a number it cannot hold as a syntax error; the description's checks refuse it
// by name instead. Each such token is replaced by `inf` (a TOML float of the same sign) and
// remembered as written, by its line and column, until the text parses.
struct Parsed {
  toml::table table;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> huge;  // (line, column) -> text
  std::string error;                                                    // empty: parsed
};

inline bool is_number_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '+' || c == '-';
}

inline Parsed parse(std::string text) {
  Parsed out;
  for (int attempt = 0; attempt < 100000; ++attempt) {
    try {
      out.table = toml::parse(text);
      return out;
    } catch (const toml::parse_error& e) {
      const std::string why(e.description());
      const auto& at = e.source().begin;
      const bool too_long = why.find("too long to identify type") != std::string::npos;
      const bool too_big = too_long || why.find("is not representable") != std::string::npos ||
                           why.find("could not be interpreted as a value") != std::string::npos;
      // The error is at the token's start (too long) or just after its end, on its line.
      std::size_t line_start = 0;
      for (std::uint32_t l = 1; l < at.line && line_start != std::string::npos; ++l) {
        const std::size_t next = text.find('\n', line_start);
        line_start = next == std::string::npos ? next : next + 1;
      }
      std::size_t begin = line_start == std::string::npos ? 0 : line_start + at.column - 1, end = begin;
      if (too_long)
        while (end < text.size() && is_number_char(text[end])) ++end;
      else
        while (begin > line_start && begin <= text.size() && is_number_char(text[begin - 1])) --begin;
      const bool numeric = begin < end && end <= text.size() &&
                           (std::isdigit(static_cast<unsigned char>(text[begin])) || text[begin] == '-' ||
                            text[begin] == '+' || text[begin] == '.');
      if (!too_big || line_start == std::string::npos || !numeric) {
        out.error =
            why + " (at line " + std::to_string(at.line) + ", column " + std::to_string(at.column) + ")";
        return out;
      }
      const std::string token = text.substr(begin, end - begin);
      out.huge[{at.line, static_cast<std::uint32_t>(begin - line_start + 1)}] = token;
      text.replace(begin, end - begin, token[0] == '-' ? "-inf" : "inf");
    }
  }
  out.error = "too many numbers out of range";
  return out;
}

inline DescriptionValue value_of(const toml::node& node, const Parsed& parsed) {
  DescriptionValue v;
  const auto& at = node.source().begin;
  if (const auto found = parsed.huge.find({at.line, at.column}); found != parsed.huge.end()) {
    v.kind = DescriptionValue::huge;
    v.text = found->second;
  } else if (const auto* i = node.as_integer()) {
    v.kind = DescriptionValue::integer;
    v.whole = i->get();
    v.number = static_cast<double>(v.whole);
  } else if (const auto* f = node.as_floating_point()) {
    v.kind = DescriptionValue::real;
    v.number = f->get();
  } else if (const auto* b = node.as_boolean()) {
    v.kind = DescriptionValue::boolean;
    v.whole = b->get();
  } else if (const auto* s = node.as_string()) {
    v.kind = DescriptionValue::string;
    v.text = s->get();
  } else if (const auto* a = node.as_array()) {
    v.kind = DescriptionValue::array;
    for (const toml::node& item : *a) v.items.push_back(value_of(item, parsed));
  } else {
    v.kind = DescriptionValue::other;
    v.text = node.is_table() ? "{...}" : "a TOML date or time";
  }
  return v;
}

inline std::string file_error_allowed(const std::string& why) { return "valid TOML (" + why + ")"; }

}  // namespace detail::description_toml

/// One TOML value (the text after `key =`, as a plan file's manipulator lines hold it); false and
/// `error` saying why when it is none.
inline bool parse_description_value(const std::string& text, DescriptionValue& out, std::string& error) {
  namespace dt = detail::description_toml;
  if (text.find('\n') != std::string::npos) return error = "expected one line", false;
  const dt::Parsed parsed = dt::parse("v = " + text + "\n");
  if (!parsed.error.empty()) return error = parsed.error, false;
  if (parsed.table.size() != 1 || !parsed.table.contains("v")) return error = "expected one value", false;
  out = dt::value_of(*parsed.table.get("v"), parsed);
  return true;
}

/// A table of a description file that is none of the description's (or not a table).
inline DescriptionError unknown_table_error(const std::string& source, const std::string& table,
                                            const std::string& value) {
  return {-1, source + ": [" + table + "]", value,
          "one of the tables [arm], [cables], [drives], [encoders], [joints], [rail]"};
}

/// A key of a description file's table that is none of the description's; -1 when it is one.
inline DescriptionError unknown_key_error(const std::string& source, const std::string& table,
                                          const std::string& key, const std::string& value) {
  std::vector<std::string> keys;
  for (const DescriptionKey& k : description_keys)
    if (table == k.table) keys.emplace_back(k.key);
  std::sort(keys.begin(), keys.end());
  std::string allowed = "one of the keys ";
  for (std::size_t i = 0; i < keys.size(); ++i) allowed += (i ? ", " : "") + keys[i];
  return {-1, source + ": [" + table + "] " + key, value, allowed};
}

/// Whether `table` is one of the description file's tables.
inline bool is_description_table(const std::string& table) noexcept {
  for (const DescriptionKey& k : description_keys)
    if (table == k.table) return true;
  return false;
}

/// The description in TOML text (`source` names it in messages: "arm.toml: [arm] sections = ...").
/// Missing keys take the prototype's values; unknown tables and keys are refused.
inline DescriptionError read_manipulator_toml(const std::string& text, const std::string& source,
                                              Manipulator& out) {
  namespace dt = detail::description_toml;
  const dt::Parsed parsed = dt::parse(text);
  if (!parsed.error.empty()) return {-1, source, "'<file>'", dt::file_error_allowed(parsed.error)};
  std::vector<DescriptionValue> storage(description_key_count);
  DescriptionValues values{};
  for (const auto& [name, node] : parsed.table) {
    const std::string table(name.str());
    const auto* entries = node.as_table();
    if (!entries || !is_description_table(table))
      return unknown_table_error(source, table, entries ? "'...'" : shown(dt::value_of(node, parsed)));
    for (const auto& [key_name, value] : *entries) {
      const std::string key(key_name.str());
      const int index = description_file_key_index(table, key);
      if (index < 0) return unknown_key_error(source, table, key, shown(dt::value_of(value, parsed)));
      storage[static_cast<std::size_t>(index)] = dt::value_of(value, parsed);
      values[static_cast<std::size_t>(index)] = &storage[static_cast<std::size_t>(index)];
    }
  }
  DescriptionError error = build_manipulator(values, DescriptionUnits::file, out);
  if (!error.ok()) error.field = source + ": " + error.field;
  return error;
}

/// `read_manipulator_toml` of a file; an unreadable file is an error naming it.
inline DescriptionError read_manipulator_file(const std::string& path, Manipulator& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {-1, path, "'<file>'", std::string("a readable file (") + std::strerror(errno) + ")"};
  std::ostringstream text;
  text << in.rdbuf();
  return read_manipulator_toml(text.str(), path, out);
}

// -- the writer -------------------------------------------------------------------------------------

/// The value of every key as the file writes it (TOML text, file units; degrees to 12 digits so
/// that 30 deg is written 30.0; one value for all when every item is the same), in file order;
/// the key indexes description_keys. total_bend_limit is left out when there is none.
inline std::vector<std::pair<int, std::string>> description_entries(const Manipulator& m) {
  const auto real = [](double x) { return python_float_text(x); };
  const auto angle = [](double x) { return python_float_text(file_degrees(x)); };
  const auto whole = [](std::int64_t x) { return std::to_string(x); };
  // A list, or its one value when all are the same (and `collapse`).
  const auto list = [](const std::vector<std::string>& items, bool collapse) {
    bool same = !items.empty();
    for (const std::string& item : items) same = same && item == items.front();
    if (collapse && same) return items.front();
    std::string out = "[";
    for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
    return out + "]";
  };
  const int n = m.sections(), cables = m.feed_axis();
  const auto each = [](int count, auto text) {
    std::vector<std::string> out;
    for (int i = 0; i < count; ++i) out.push_back(text(i));
    return out;
  };
  std::vector<std::pair<int, std::string>> out;
  out.emplace_back(key_sections, whole(n));
  out.emplace_back(key_length, list(each(n, [&](int j) { return real(m.lengths[j]); }), true));
  out.emplace_back(key_yaw_limit, list(each(n, [&](int j) { return angle(m.angle_limits(j, 0)); }), true));
  out.emplace_back(key_pitch_limit, list(each(n, [&](int j) { return angle(m.angle_limits(j, 1)); }), true));
  if (std::isfinite(m.total_bend_limit)) out.emplace_back(key_total_bend_limit, angle(m.total_bend_limit));
  out.emplace_back(key_cable_radius, real(m.cable_radius));
  out.emplace_back(key_disc_offset, real(m.disc_offset));
  out.emplace_back(key_cable_phase, list(each(n, [&](int j) { return angle(m.cable_phase[j]); }), false));
  out.emplace_back(key_rail_stroke, real(m.rail_stroke));
  out.emplace_back(key_base_height, real(m.base_height));
  out.emplace_back(key_cable_lead, real(m.cable_lead));
  out.emplace_back(key_feed_lead, real(m.feed_lead));
  out.emplace_back(key_counts_per_rev, whole(static_cast<std::int64_t>(m.counts_per_rev)));
  out.emplace_back(key_cable_direction,
                   list(each(cables, [&](int a) { return whole(m.axis_direction[a]); }), true));
  out.emplace_back(key_feed_direction, whole(m.axis_direction[cables]));
  out.emplace_back(key_cable_node_ids, list(each(cables, [&](int a) { return whole(m.node_id[a]); }), false));
  out.emplace_back(key_feed_node_id, whole(m.node_id[cables]));
  out.emplace_back(key_cable_max_velocity, real(m.speeds.cable_max_velocity));
  out.emplace_back(key_cable_max_acceleration, real(m.speeds.cable_max_acceleration));
  out.emplace_back(key_feed_max_velocity, real(m.speeds.feed_max_velocity));
  out.emplace_back(key_feed_max_acceleration, real(m.speeds.feed_max_acceleration));
  const EncoderChain& e = m.encoders;
  out.emplace_back(key_encoder_order, list(each(2 * n,
                                                [&](int d) {
                                                  return "\"" + std::to_string(e.joint[d]) +
                                                         (e.axis[d] == 0 ? ".yaw" : ".pitch") + "\"";
                                                }),
                                           false));
  out.emplace_back(key_encoder_zero, list(each(2 * n, [&](int d) { return whole(e.zero[d]); }), true));
  out.emplace_back(key_encoder_period, real(e.period));
  out.emplace_back(key_spi_frequency, real(e.spi_frequency));
  return out;
}

/// The comment of every key in the file: meaning, unit, what is allowed (description_keys order).
inline constexpr const char* description_key_notes[] = {
    "N, sections; every per-section list below has N entries",
    "L_j, length of each section: one value, or one per section",
    "|alpha_j| (yaw, about z) <= this, 0 < value < 90: one, or per joint",
    "|theta_j| (pitch, about the yawed x) <= this, likewise",
    "optional: each joint's total bend <= this",
    "r, radius of the circle the cables run on",
    "h, joint centre to each disc face (straight gap 2h); the discs touch at a bend of 2 atan(h/r), which "
    "every limit must stay below",
    "angle of cable 0 of each section (its 3 cables are 120 deg apart)",
    "feed travel of the base along +Y",
    "constant height (Z) of the rail axis",
    "cable ball screw lead, mm per motor revolution",
    "feed ball screw lead, mm per motor revolution",
    "motor position counts per revolution (every drive)",
    "+1 or -1: sign from cable length change to counts; one or 3N (cable i of section k at 3(k-1)+i)",
    "+1 or -1: sign from feed travel to counts",
    "CANopen node id (1..127) of each cable drive, 3N, section-major",
    "CANopen node id (1..127) of the feed drive",
    "profile velocity limit of every cable axis",
    "profile acceleration limit of every cable axis",
    "profile velocity limit of the feed",
    "profile acceleration limit of the feed",
    "joint.axis each AS5048A measures, the device nearest the master's MOSI first",
    "raw reading (0..16383) of each device at zero angle: one or one per device; `serpentine encoders "
    "--zero` measures it on the straight arm",
    "sampling period of the encoder chain, s",
    "SPI clock, Hz (the AS5048A allows at most 10 MHz)",
};

namespace detail::description_toml {

inline constexpr const char* header =
    "# serpentine manipulator description: lengths in mm, angles in degrees (named so in the keys).\n"
    "# Every key may be left out: a missing key takes the value of the paper's prototype. A value\n"
    "# per section, per joint or per axis is one number for all, or a list with one per item.\n"
    "# Check the file with `serpentine info FILE`; `serpentine init FILE --sections N` writes the\n"
    "# per-section lists below for another number of sections.";
inline constexpr std::size_t comment_column = 38;  // where the comment of a short line starts
inline constexpr std::size_t width = 110;          // longer lines put their comment above; long arrays wrap

// The note as comment lines of at most width - 2 characters, words kept whole.
inline std::vector<std::string> wrapped(const std::string& note) {
  std::vector<std::string> lines;
  std::istringstream words(note);
  std::string word, line;
  while (words >> word) {
    if (line.empty())
      line = "# " + word;
    else if (line.size() + 1 + word.size() <= width - 2)
      line += " " + word;
    else
      lines.push_back(line), line = "#   " + word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

inline void entry(std::vector<std::string>& lines, const std::string& key, const std::string& value,
                  const std::string& note) {
  const std::string line = key + " = " + value;
  if (line.size() > width && value.front() == '[') {
    // a long array over several lines (TOML allows newlines inside arrays)
    for (const std::string& above : wrapped(note)) lines.push_back(above);
    lines.push_back(key + " = [");
    std::string row = "   ";
    std::istringstream items(value.substr(1, value.size() - 2));
    std::string item;
    while (std::getline(items, item, ',')) {
      if (!item.empty() && item[0] == ' ') item.erase(0, 1);
      if (row.size() + item.size() + 2 > width) lines.push_back(row), row = "   ";
      row += " " + item + ",";
    }
    lines.push_back(row);
    lines.push_back("]");
    return;
  }
  if (note.empty()) return lines.push_back(line);
  std::string padded = line;
  if (padded.size() < comment_column - 1) padded.resize(comment_column - 1, ' ');
  padded += " # " + note;
  if (padded.size() <= width) return lines.push_back(padded);
  for (const std::string& above : wrapped(note)) lines.push_back(above);
  lines.push_back(line);
}

}  // namespace detail::description_toml

/// The description file of `m`: every key with its comment (the optional total bend limit shown
/// commented out when there is none).
inline std::string write_manipulator_toml(const Manipulator& m) {
  namespace dt = detail::description_toml;
  const std::vector<std::pair<int, std::string>> entries = description_entries(m);
  std::vector<std::string> lines{dt::header};
  const char* table = "";
  for (int k = 0; k < description_key_count; ++k) {
    const DescriptionKey& d = description_keys[k];
    if (std::string(table) != d.table) lines.push_back(std::string("\n[") + (table = d.table) + "]");
    const auto found =
        std::find_if(entries.begin(), entries.end(), [&](const auto& e) { return e.first == k; });
    if (found != entries.end())
      dt::entry(lines, d.key, found->second, description_key_notes[k]);
    else if (k == key_total_bend_limit)
      dt::entry(lines, std::string("# ") + d.key, "40.0", description_key_notes[k]);
  }
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

}  // namespace serpentine
