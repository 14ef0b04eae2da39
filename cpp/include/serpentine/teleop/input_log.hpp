#pragma once
// The input log of docs/design.md §14: JSON lines, one object per sample,
//     {"t": 0.05, "yaw": 0, "pitch": 0.5, "feed": 1, "enable": true}
// plus the optional buttons "quick_stop" and "aim" (false when absent). t is in seconds and never
// goes back; yaw, pitch and feed lie in [-1, 1]; enable is required (a log that does not say
// whether the dead-man is held cannot be flown). Parsed with nlohmann/json (Debian
// nlohmann-json3-dev, or the nlohmann-json wheel for the Python build); every bad line is refused
// with its number, the key and what is allowed, and a duplicate key is refused rather than one
// value silently winning. The writer prints numbers in their shortest round-trip form, so that a
// recorded log replays bit for bit. Parsing allocates: it runs where the input is read, not in
// the executor.

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "serpentine/teleop/command.hpp"

namespace serpentine::teleop {

/// A refused input-log line: where (source, 1-based line), which key ("" for the line as a whole)
/// and what was wrong, in `what()`.
class InputLogError : public std::runtime_error {
 public:
  InputLogError(const std::string& message, int line, std::string key)
      : std::runtime_error(message), line_(line), key_(std::move(key)) {}
  int line() const noexcept { return line_; }
  const std::string& key() const noexcept { return key_; }

 private:
  int line_;
  std::string key_;
};

/// Reads an input log line by line (a file, or a pipe as the lines come), checking each line
/// and that t never goes back.
class InputLogReader {
 public:
  explicit InputLogReader(std::string source = "input log") : source_(std::move(source)) {}

  /// The command on the next line (`text` without its newline); throws InputLogError.
  Command read_line(std::string_view text) {
    ++line_;
    nlohmann::json j;
    std::string duplicate;
    std::vector<std::string> seen;
    const nlohmann::json::parser_callback_t on_key = [&](int depth, nlohmann::json::parse_event_t event,
                                                         nlohmann::json& parsed) {
      if (event == nlohmann::json::parse_event_t::key && depth == 1 && parsed.is_string()) {
        const std::string& key = parsed.get_ref<const std::string&>();
        for (const std::string& s : seen)
          if (s == key && duplicate.empty()) duplicate = key;
        seen.push_back(key);
      }
      return true;
    };
    try {
      j = nlohmann::json::parse(text.begin(), text.end(), on_key);
    } catch (const nlohmann::json::parse_error& e) {
      std::string why = e.what();
      const auto colon = why.find("syntax error");
      fail("", "not JSON (" + (colon == std::string::npos ? why : why.substr(colon)) +
                   "): expected one object such as " + example);
    }
    if (!j.is_object())
      fail("", std::string("expected one JSON object such as ") + example + ", got " + shown(j));
    if (!duplicate.empty()) fail(duplicate, "appears twice: expected each key once");
    for (const auto& item : j.items()) {
      bool known = false;
      for (const char* k : command_keys) known = known || item.key() == k;
      if (!known) {
        std::string allowed;
        for (const char* k : command_keys) allowed += std::string(allowed.empty() ? "" : ", ") + k;
        fail(item.key(), "is not an input-log key: expected one of " + allowed);
      }
    }
    Command c;
    c.t = number(j, "t", -std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                 "a time in seconds");
    if (c.t < last_t_) {
      std::ostringstream why;
      why.precision(17);
      why << "= " << c.t << " goes back: expected t >= " << last_t_ << ", the previous line's";
      fail("t", why.str());
    }
    c.yaw = number(j, "yaw", -1.0, 1.0, "a number in [-1, 1]");
    c.pitch = number(j, "pitch", -1.0, 1.0, "a number in [-1, 1]");
    c.feed = number(j, "feed", -1.0, 1.0, "a number in [-1, 1]");
    c.enable = flag(j, "enable", true);
    c.quick_stop = flag(j, "quick_stop", false);
    c.aim = flag(j, "aim", false);
    last_t_ = c.t;
    return c;
  }

  int line() const noexcept { return line_; }
  const std::string& source() const noexcept { return source_; }

 private:
  static constexpr const char* example = R"({"t": 0.05, "yaw": 0, "pitch": 0, "feed": 1, "enable": true})";

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    std::string message = source_ + " line " + std::to_string(line_) + ": ";
    if (!key.empty()) message += "key \"" + key + "\" ";
    throw InputLogError(message + what, line_, key);
  }

  static std::string shown(const nlohmann::json& j) {
    const std::string text = j.dump();
    return text.size() <= 40 ? text : text.substr(0, 37) + "...";
  }

  double number(const nlohmann::json& j, const char* key, double lo, double hi, const char* allowed) const {
    const auto it = j.find(key);
    if (it == j.end()) fail(key, std::string("is missing: expected ") + allowed);
    const double v = it->is_number() ? it->get<double>() : std::numeric_limits<double>::quiet_NaN();
    if (!(it->is_number() && std::isfinite(v) && v >= lo && v <= hi))
      fail(key, std::string("= ") + shown(*it) + ": expected " + allowed);
    return v;
  }

  bool flag(const nlohmann::json& j, const char* key, bool required) const {
    const auto it = j.find(key);
    if (it == j.end()) {
      if (required) fail(key, "is missing: expected true or false (the dead-man: false halts the arm)");
      return false;
    }
    if (!it->is_boolean()) fail(key, "= " + shown(*it) + ": expected true or false");
    return it->get<bool>();
  }

  std::string source_;
  int line_ = 0;
  double last_t_ = -std::numeric_limits<double>::infinity();
};

/// Every command of a log read from `in` (`source` names it in errors).
inline std::vector<Command> read_input_log(std::istream& in, const std::string& source = "input log") {
  InputLogReader reader(source);
  std::vector<Command> out;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    out.push_back(reader.read_line(line));
  }
  return out;
}

/// Every command of the log file at `path`; throws InputLogError (line 0) when it cannot be read.
inline std::vector<Command> read_input_log_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputLogError("input log '" + path + "': cannot open it", 0, "");
  return read_input_log(in, "input log '" + path + "'");
}

/// One log line for `c` (without the newline): the five required keys, then the buttons that are
/// pressed.
inline std::string input_log_line(const Command& c) {
  nlohmann::ordered_json j;
  j["t"] = c.t;
  j["yaw"] = c.yaw;
  j["pitch"] = c.pitch;
  j["feed"] = c.feed;
  j["enable"] = c.enable;
  if (c.quick_stop) j["quick_stop"] = true;
  if (c.aim) j["aim"] = true;
  return j.dump();
}

/// The same line, written into `out` (at least `input_log_line_max` bytes) without allocating, for
/// a recorder in a control loop: numbers in their shortest round-trip form (std::to_chars), so
/// the line reads back to the same Command bit for bit. Returns the length.
inline constexpr std::size_t input_log_line_max = 192;
inline std::size_t format_input_log_line(const Command& c, char* out, std::size_t size) noexcept {
  if (size < input_log_line_max) return 0;
  char* p = out;
  char* const end = out + size;
  const auto text = [&](const char* s) {
    const std::size_t n = std::strlen(s);
    std::memcpy(p, s, n);
    p += n;
  };
  const auto number = [&](const char* key, double v) {
    text(key);
    p = std::to_chars(p, end, v).ptr;
  };
  number("{\"t\": ", c.t);
  number(", \"yaw\": ", c.yaw);
  number(", \"pitch\": ", c.pitch);
  number(", \"feed\": ", c.feed);
  text(c.enable ? ", \"enable\": true" : ", \"enable\": false");
  if (c.quick_stop) text(", \"quick_stop\": true");
  if (c.aim) text(", \"aim\": true");
  text("}");
  return static_cast<std::size_t>(p - out);
}

}  // namespace serpentine::teleop
