#pragma once
// What is on the bus, and whether each drive can run serpentine (docs/design.md §9): a sans-IO
// prober that reads, by expedited SDO upload, each node's device type 0x1000, identity 0x1018,
// supported drive modes 0x6502, heartbeat producer 0x1017, error register 0x1001 and error code
// 0x603F, the objects the bring-up needs or may skip, and its current PDO maps (0x1400..0x1403 /
// 0x1600..0x1603, 0x1800..0x1803 / 0x1A00..0x1A03: COB-ID, transmission type, mapped objects).
//
// Frames and time in, frames out, like the Controller: `start`, then `receive` every frame,
// `tick` with the time, and send `tx_front` / `tx_pop` while `tx_pending`. Every node has one
// SDO outstanding and all nodes are asked at once, so a scan of 1..127 on which nobody answers
// takes one SDO timeout, not 127. A transfer's timeout counts from `tx_pop` (the frame left),
// not from the moment it was queued, so a slow TX queue cannot make a node look absent.
// A node that does not answer 0x1000 is absent and asked nothing more; an object that answers
// abort 0x06020000 / 0x06090011 is reported absent, never fatal.

#include <algorithm>
#include <array>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/pdo_config.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::canopen {

// ---------------------------------------------------------------------------------------------
// What the bring-up (controller.hpp, begin_configuring) writes or reads, object by object.

/// Objects the bring-up cannot do without: `required_objects` (object_dictionary.hpp) and the
/// ones it writes or polls with no fallback (0x6061 polled after 0x6060, 0x6081 and 0x6083).
inline constexpr std::uint16_t probe_required_objects[] = {0x1000, 0x1017, 0x6040, 0x6041, 0x6060,
                                                           0x6061, 0x6064, 0x607A, 0x6081, 0x6083};
/// Objects the bring-up writes where the drive has them and skips (with a note) where not, in
/// its order (detail/controller_bring_up.hpp, add_optional).
inline constexpr std::uint16_t probe_optional_objects[] = {0x607D, 0x607F, 0x6084, 0x605A,
                                                           0x6085, 0x6007, 0x6067, 0x1016};

/// 0x6502 bits (CiA 402 table "supported drive modes").
namespace drive_mode_bit {
inline constexpr std::uint32_t profile_position = 1u << 0;
inline constexpr std::uint32_t cyclic_synchronous_position = 1u << 7;
}  // namespace drive_mode_bit

/// The modes of 0x6502 by name ("PP, CSP, HM"), or "none"; returns the length written.
inline std::size_t drive_modes_text(std::uint32_t modes, char* out, std::size_t size) noexcept {
  static constexpr const char* names[10] = {"PP", "VL", "PV", "TQ", "bit 4", "HM", "IP", "CSP", "CSV", "CST"};
  if (size == 0) return 0;
  out[0] = '\0';
  std::size_t n = 0;
  const auto add = [&](const char* text) {
    const int w = std::snprintf(out + n, size - n, "%s%s", n ? ", " : "", text);
    if (w > 0) n = std::min(size - 1, n + static_cast<std::size_t>(w));
  };
  for (int b = 0; b < 10; ++b)
    if (modes & (1u << b)) add(names[b]);
  if (modes & 0xFFFFFC00u) add("manufacturer-specific");
  if (n == 0) n = static_cast<std::size_t>(std::snprintf(out, size, "none"));
  return n;
}

// ---------------------------------------------------------------------------------------------
// What a node answered.

/// One upload and what came of it.
struct ObjectRead {
  enum class Result : std::uint8_t {
    value,      ///< `value` (`size` bytes)
    absent,     ///< abort 0x06020000 or 0x06090011: the drive has no such object / sub-index
    aborted,    ///< another abort: `abort_code`; the object exists
    no_answer,  ///< timed out
    error,      ///< an answer that did not fit (segmented, malformed)
  };
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  Result result = Result::no_answer;
  std::uint32_t value = 0;
  std::uint8_t size = 0;
  std::uint32_t abort_code = 0;
  /// The object is there (it answered with a value or an abort other than "no such object").
  bool exists() const noexcept { return result == Result::value || result == Result::aborted; }
  bool has_value() const noexcept { return result == Result::value; }
};

/// One PDO as the node has it now.
struct ProbedPdo {
  bool receive = true;      ///< RPDO (host -> drive), else TPDO
  std::uint8_t number = 1;  ///< 1..4
  bool present = false;     ///< its communication parameter answered
  std::uint32_t cob_id = 0;
  std::uint8_t transmission = 0;
  bool transmission_known = false;
  std::uint8_t count = 0;  ///< mapped objects (mapping sub 0)
  bool count_known = false;
  std::array<std::uint32_t, 8> entries{};  ///< index << 16 | sub << 8 | bits
  bool enabled() const noexcept { return present && !(cob_id & pdo::not_valid); }
  std::uint16_t communication() const noexcept {
    return static_cast<std::uint16_t>((receive ? pdo::rpdo_communication : pdo::tpdo_communication) + number -
                                      1);
  }
  std::uint16_t mapping() const noexcept { return static_cast<std::uint16_t>(communication() + 0x200); }
};

enum class ProbeVerdict : std::uint8_t {
  absent,  ///< no answer to 0x1000
  ready,   ///< a CiA 402 drive with profile position and every object the bring-up needs
  unfit,   ///< answered, but serpentine cannot run it: `reasons` say why
};

inline const char* probe_verdict_name(ProbeVerdict v) noexcept {
  switch (v) {
    case ProbeVerdict::absent:
      return "absent";
    case ProbeVerdict::ready:
      return "ready for serpentine";
    case ProbeVerdict::unfit:
      return "unfit for serpentine";
  }
  return "?";
}

/// Everything one node answered, in the order asked.
struct NodeProbe {
  std::uint8_t node = 0;
  bool answered = false;  ///< it answered 0x1000 (with a value or an abort)
  bool finished = false;
  std::vector<ObjectRead> reads;
  std::int64_t finished_ns = -1;

  const ObjectRead* find(std::uint16_t index, std::uint8_t sub = 0) const noexcept {
    for (const ObjectRead& r : reads)
      if (r.index == index && r.sub == sub) return &r;
    return nullptr;
  }
  /// The value of index:sub when it answered one.
  bool value(std::uint16_t index, std::uint8_t sub, std::uint32_t& out) const noexcept {
    const ObjectRead* r = find(index, sub);
    if (!r || !r->has_value()) return false;
    out = r->value;
    return true;
  }

  /// The objects that answered, as an EDS would list them: what fit_pdo_layout and the
  /// bring-up's object checks take.
  DriveObjects objects() const {
    DriveObjects o;
    o.known = answered;
    o.source = "SDO probe of node " + std::to_string(node);
    for (const ObjectRead& r : reads)
      if (r.exists()) o.entries.push_back({r.index, r.sub, ObjectAccessType::read_write});
    std::sort(o.entries.begin(), o.entries.end(), [](const DictionaryEntry& a, const DictionaryEntry& b) {
      return a.index < b.index || (a.index == b.index && a.sub < b.sub);
    });
    return o;
  }

  ProbedPdo pdo(bool receive, std::uint8_t number) const noexcept {
    ProbedPdo p;
    p.receive = receive;
    p.number = number;
    std::uint32_t v = 0;
    p.present = value(p.communication(), 1, p.cob_id);
    if (value(p.communication(), 2, v))
      p.transmission = static_cast<std::uint8_t>(v), p.transmission_known = true;
    if (value(p.mapping(), 0, v))
      p.count = static_cast<std::uint8_t>(std::min<std::uint32_t>(v, 8)), p.count_known = true;
    for (std::uint8_t k = 0; k < p.count; ++k)
      value(p.mapping(), static_cast<std::uint8_t>(k + 1), p.entries[k]);
    return p;
  }

  /// The RPDO / TPDO numbers the bring-up would take given these objects (fit_pdo_layout), and
  /// whether they can hold its two objects.
  PdoLayout layout(bool& fits) const {
    const DriveObjects o = objects();
    const PdoLayout l = fit_pdo_layout(PdoLayout{}, o);
    const auto holds_two = [&](std::uint16_t communication, std::uint16_t mapping) {
      return o.find(communication, 1) && o.find(communication, 2) && o.find(mapping, 0) &&
             o.find(mapping, 1) && o.find(mapping, 2);
    };
    fits = holds_two(l.rpdo_communication(), l.rpdo_mapping()) &&
           holds_two(l.tpdo_communication(), l.tpdo_mapping());
    return l;
  }

  ProbeVerdict verdict() const {
    if (!answered) return ProbeVerdict::absent;
    return reasons().empty() ? ProbeVerdict::ready : ProbeVerdict::unfit;
  }

  /// Why serpentine cannot run this drive, one line each; empty when it can (or it is absent).
  std::vector<std::string> reasons() const {
    std::vector<std::string> out;
    if (!answered) return out;
    char text[160];
    std::uint32_t type = 0;
    if (!value(0x1000, 0, type))
      out.emplace_back("no device type 0x1000");
    else if ((type & 0xFFFF) != 0x0192) {
      std::snprintf(text, sizeof text, "device type 0x%08X is profile %u, not CiA 402", type, type & 0xFFFF);
      out.emplace_back(text);
    }
    std::uint32_t modes = 0;
    if (value(object::supported_drive_modes, 0, modes) && !(modes & drive_mode_bit::profile_position)) {
      char names[96];
      drive_modes_text(modes, names, sizeof names);
      std::snprintf(text, sizeof text, "no profile position mode (0x6502 = 0x%08X: %s)", modes, names);
      out.emplace_back(text);
    }
    for (const std::uint16_t index : probe_required_objects) {
      if (index == 0x1000) continue;
      const ObjectRead* r = find(index, 0);
      if (r && r->exists()) continue;
      std::snprintf(text, sizeof text, "%s 0x%04X (%s)",
                    r && r->result == ObjectRead::Result::absent ? "lacks" : "no answer from", index,
                    object_name(index));
      out.emplace_back(text);
    }
    bool fits = false;
    const PdoLayout l = layout(fits);
    if (!fits) {
      std::snprintf(text, sizeof text,
                    "no RPDO and TPDO whose maps hold two objects (the bring-up maps 0x6040 + 0x607A and "
                    "0x6041 + 0x6064; tried RPDO%u / TPDO%u)",
                    l.rpdo, l.tpdo);
      out.emplace_back(text);
    }
    return out;
  }
};

// ---------------------------------------------------------------------------------------------
// The prober.

struct ProbeConfig {
  std::vector<std::uint8_t> nodes;  ///< the nodes to ask; empty: 1..127
  std::int64_t sdo_timeout_ns = SdoClient::default_timeout_ns;
};

class Prober {
 public:
  /// Throws std::invalid_argument for a node id outside 1..127, a repeated one, or a timeout <= 0.
  explicit Prober(const ProbeConfig& config) : timeout_ns_(config.sdo_timeout_ns) {
    if (timeout_ns_ <= 0)
      throw std::invalid_argument("sdo_timeout_ns: expected > 0, got " + std::to_string(timeout_ns_));
    std::vector<std::uint8_t> nodes = config.nodes;
    if (nodes.empty())
      for (int n = 1; n <= max_node_id; ++n) nodes.push_back(static_cast<std::uint8_t>(n));
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (!valid_node_id(nodes[i]))
        throw std::invalid_argument("node: expected 1..127, got " + std::to_string(nodes[i]));
      for (std::size_t j = 0; j < i; ++j)
        if (nodes[j] == nodes[i])
          throw std::invalid_argument("node " + std::to_string(nodes[i]) + " appears twice");
    }
    for (const std::uint8_t n : nodes) {
      slots_.push_back(Slot{SdoClient(n, timeout_ns_), {}, 0, false});
      probes_.push_back(NodeProbe{});
      probes_.back().node = n;
      slot_of_[n] = static_cast<int>(slots_.size() - 1);
    }
  }

  /// Queues the first request of every node.
  void start(std::int64_t now_ns) {
    started_ns_ = now_ns;
    started_ = true;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      slots_[i].plan.push_back({object::device_type, 0});
      issue(i);
    }
  }

  /// Offers a received frame (anything; only SDO answers of probed nodes are taken).
  void receive(const CanFrame& frame, std::int64_t now_ns) {
    if (frame.id < cob::sdo_tx(1) || frame.id > cob::sdo_tx(max_node_id)) return;
    const int s = slot_of_[frame.id - cob::sdo_tx(0)];
    if (s < 0) return;
    Slot& slot = slots_[static_cast<std::size_t>(s)];
    if (!slot.client.receive(frame, now_ns)) return;
    settle(static_cast<std::size_t>(s), now_ns);
  }

  /// Declares timeouts; true once every node is done.
  bool tick(std::int64_t now_ns) {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      Slot& slot = slots_[i];
      if (slot.client.busy() && slot.client.tick(now_ns) == SdoStatus::timed_out) settle(i, now_ns);
    }
    return done();
  }

  bool tx_pending() const noexcept { return !tx_.empty(); }
  std::size_t tx_size() const noexcept { return tx_.size(); }
  const CanFrame& tx_front() const noexcept { return tx_.front().frame; }
  /// The front frame was sent at `now_ns`: its transfer's timeout starts now.
  void tx_pop(std::int64_t now_ns) {
    const Tx tx = tx_.front();
    tx_.pop_front();
    ++frames_sent_;
    if (tx.slot < 0) return;  // an abort: nothing to wait for
    Slot& slot = slots_[static_cast<std::size_t>(tx.slot)];
    CanFrame request;
    slot.client.upload(tx.index, tx.sub, now_ns, request);
  }

  bool started() const noexcept { return started_; }
  bool done() const noexcept {
    if (!started_) return false;
    for (const NodeProbe& p : probes_)
      if (!p.finished) return false;
    return tx_.empty();
  }
  std::int64_t started_ns() const noexcept { return started_ns_; }
  /// When the last node finished (-1 while running).
  std::int64_t finished_ns() const noexcept {
    if (!done()) return -1;
    std::int64_t last = started_ns_;
    for (const NodeProbe& p : probes_) last = std::max(last, p.finished_ns);
    return last;
  }
  std::int64_t sdo_timeout_ns() const noexcept { return timeout_ns_; }
  std::uint64_t frames_sent() const noexcept { return frames_sent_; }
  std::uint64_t answers_received() const noexcept { return answers_; }
  const std::vector<NodeProbe>& nodes() const noexcept { return probes_; }
  const NodeProbe* node(std::uint8_t id) const noexcept {
    const int s = id <= max_node_id ? slot_of_[id] : -1;
    return s < 0 ? nullptr : &probes_[static_cast<std::size_t>(s)];
  }

 private:
  struct Key {
    std::uint16_t index;
    std::uint8_t sub;
  };
  struct Slot {
    SdoClient client;
    std::vector<Key> plan;  // what to ask, in order; grows as answers come (PDO maps)
    std::size_t next;
    bool waiting;  // a request is queued or in flight
  };
  struct Tx {
    CanFrame frame;
    int slot;  // -1: an abort frame
    std::uint16_t index;
    std::uint8_t sub;
  };

  // Queues the next request of slot `i`, or marks the node finished.
  void issue(std::size_t i) {
    Slot& slot = slots_[i];
    if (slot.next >= slot.plan.size()) {
      NodeProbe& p = probes_[i];
      if (!p.finished) p.finished = true;
      return;
    }
    const Key k = slot.plan[slot.next++];
    slot.waiting = true;
    tx_.push_back(
        {sdo_upload_request(slot.client.node(), k.index, k.sub), static_cast<int>(i), k.index, k.sub});
  }

  void settle(std::size_t i, std::int64_t now_ns) {
    Slot& slot = slots_[i];
    NodeProbe& p = probes_[i];
    SdoClient& c = slot.client;
    ObjectRead r;
    r.index = c.index();
    r.sub = c.sub();
    switch (c.status()) {
      case SdoStatus::done:
        r.result = ObjectRead::Result::value;
        r.value = c.value();
        r.size = c.size();
        ++answers_;
        break;
      case SdoStatus::aborted:
        r.abort_code = c.abort_code();
        r.result = c.abort_code() == sdo_abort::no_object || c.abort_code() == sdo_abort::no_sub_index
                       ? ObjectRead::Result::absent
                       : ObjectRead::Result::aborted;
        ++answers_;
        break;
      case SdoStatus::timed_out:
      case SdoStatus::protocol_error:
        r.result =
            c.status() == SdoStatus::timed_out ? ObjectRead::Result::no_answer : ObjectRead::Result::error;
        tx_.push_back({c.abort_frame(), -1, 0, 0});  // let the server drop the transfer too
        break;
      default:
        return;
    }
    c.reset();
    slot.waiting = false;
    p.reads.push_back(r);
    p.finished_ns = now_ns;
    if (r.index == object::device_type && r.sub == 0) {
      p.answered = r.result != ObjectRead::Result::no_answer;
      if (p.answered) plan_drive(slot);
    } else if (pdo_object_name(r.index)) {
      plan_pdo(slot, r);
    }
    issue(i);
  }

  // After 0x1000 answered: the rest of what is asked, in the order it is reported.
  static void plan_drive(Slot& slot) {
    for (std::uint8_t sub = 0; sub <= 4; ++sub) slot.plan.push_back({0x1018, sub});
    for (const std::uint16_t index : {object::supported_drive_modes, object::producer_heartbeat_time,
                                      object::error_register, object::error_code})
      slot.plan.push_back({index, 0});
    for (const std::uint16_t index : probe_required_objects)
      if (index != object::device_type && index != object::producer_heartbeat_time)
        slot.plan.push_back({index, 0});
    for (const std::uint16_t index : probe_optional_objects) slot.plan.push_back({index, 0});
    for (std::uint8_t n = 0; n < 4; ++n)
      slot.plan.push_back({static_cast<std::uint16_t>(pdo::rpdo_communication + n), 1});
    for (std::uint8_t n = 0; n < 4; ++n)
      slot.plan.push_back({static_cast<std::uint16_t>(pdo::tpdo_communication + n), 1});
  }

  // A PDO's communication sub 1 answered: its type and map; its map's sub 0: the entries (and
  // sub 1, 2 whatever the count, which tells whether the map can hold the bring-up's two).
  static void plan_pdo(Slot& slot, const ObjectRead& r) {
    const bool communication = (r.index & 0x0200) == 0;
    if (communication && r.sub == 1 && r.exists()) {
      slot.plan.push_back({r.index, 2});
      slot.plan.push_back({static_cast<std::uint16_t>(r.index + 0x200), 0});
    } else if (!communication && r.sub == 0 && r.has_value()) {
      const std::uint32_t count = std::min<std::uint32_t>(r.value, 8);
      for (std::uint32_t k = 1; k <= std::max<std::uint32_t>(count, 2); ++k)
        slot.plan.push_back({r.index, static_cast<std::uint8_t>(k)});
    }
  }

  std::int64_t timeout_ns_;
  std::vector<Slot> slots_;
  std::vector<NodeProbe> probes_;
  std::array<int, 128> slot_of_ = make_empty_index();
  std::deque<Tx> tx_;
  bool started_ = false;
  std::int64_t started_ns_ = 0;
  std::uint64_t frames_sent_ = 0, answers_ = 0;

  static std::array<int, 128> make_empty_index() noexcept {
    std::array<int, 128> a{};
    a.fill(-1);
    return a;
  }
};

// ---------------------------------------------------------------------------------------------
// Node lists.

namespace detail {
inline bool parse_node_id(const std::string& text, long lo, long hi, long& out) {
  if (text.empty() || text.size() > 3) return false;
  long v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  if (v < lo || v > hi) return false;
  out = v;
  return true;
}
}  // namespace detail

/// "1-19,25" -> 1, 2, ..., 19, 25 (what --nodes takes). False with `error` naming the item for
/// anything else: ids outside 1..127, an empty item, a range backwards, a node twice.
inline bool parse_node_list(const std::string& text, std::vector<std::uint8_t>& nodes, std::string& error) {
  nodes.clear();
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    const std::size_t dash = item.find('-');
    long first = 0, last = 0;
    const bool ok = dash == std::string::npos
                        ? detail::parse_node_id(item, 1, 127, first) && (last = first, true)
                        : detail::parse_node_id(item.substr(0, dash), 1, 127, first) &&
                              detail::parse_node_id(item.substr(dash + 1), 1, 127, last) && first <= last;
    if (!ok) {
      error = "'" + item + "' in '" + text + "': expected a node id 1..127 or a range FIRST-LAST";
      return false;
    }
    for (long n = first; n <= last; ++n) {
      for (const std::uint8_t seen : nodes)
        if (seen == n) {
          error = "node " + std::to_string(n) + " appears twice in '" + text + "'";
          return false;
        }
      nodes.push_back(static_cast<std::uint8_t>(n));
    }
    at = comma + 1;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// In words: what both command lines print (serpentine-can probe, serpentine drives).

namespace detail {
inline std::string probe_printf(const char* format, ...) __attribute__((format(printf, 1, 2)));
inline std::string probe_printf(const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}
inline std::string read_text(const ObjectRead* r, const char* format = "0x%08X") {
  if (!r) return "not read";
  switch (r->result) {
    case ObjectRead::Result::value:
      return probe_printf(format, r->value);
    case ObjectRead::Result::absent:
      return "absent";
    case ObjectRead::Result::aborted:
      return probe_printf("abort 0x%08X (%s)", r->abort_code, sdo_abort_message(r->abort_code));
    case ObjectRead::Result::no_answer:
      return "no answer";
    case ObjectRead::Result::error:
      return "unreadable answer";
  }
  return "?";
}
}  // namespace detail

/// The node as a table a person reads: identity, device type, modes, heartbeat, errors, the
/// objects the bring-up touches that it lacks, its PDO maps and the verdict with its reasons.
inline std::string describe_probe(const NodeProbe& p,
                                  std::int64_t sdo_timeout_ns = SdoClient::default_timeout_ns) {
  using detail::probe_printf;
  using detail::read_text;
  std::string s;
  const ProbeVerdict v = p.verdict();
  if (v == ProbeVerdict::absent)
    return probe_printf("node %u: absent (no answer to 0x1000 within %.0f ms)\n", p.node,
                        sdo_timeout_ns * 1e-6);
  s += probe_printf("node %u: %s\n", p.node, probe_verdict_name(v));
  const auto row = [&](const char* name, const std::string& value) {
    s += probe_printf("  %-16s %s\n", name, value.c_str());
  };
  const char* identity[4] = {"vendor-ID", "product code", "revision", "serial number"};
  for (std::uint8_t sub = 1; sub <= 4; ++sub) row(identity[sub - 1], read_text(p.find(0x1018, sub)));
  std::uint32_t x = 0;
  std::string type = read_text(p.find(0x1000));
  if (p.value(0x1000, 0, x))
    type +=
        (x & 0xFFFF) == 0x0192 ? " (CiA 402 drive)" : probe_printf(" (profile %u, not CiA 402)", x & 0xFFFF);
  row("device type", type);
  std::string modes = read_text(p.find(0x6502));
  if (p.value(0x6502, 0, x)) {
    char names[96];
    drive_modes_text(x, names, sizeof names);
    modes += probe_printf(" (%s; profile position %s, cyclic synchronous position %s)", names,
                          x & drive_mode_bit::profile_position ? "yes" : "NO",
                          x & drive_mode_bit::cyclic_synchronous_position ? "yes" : "no");
  } else if (p.find(0x6502) && p.find(0x6502)->result == ObjectRead::Result::absent) {
    modes += " (profile position not confirmed)";
  }
  row("drive modes", modes);
  std::string heartbeat = read_text(p.find(0x1017), "%u ms");
  if (p.value(0x1017, 0, x) && x == 0) heartbeat += " (off)";
  row("heartbeat", heartbeat);
  std::string reg = read_text(p.find(0x1001), "0x%02X");
  if (p.value(0x1001, 0, x)) {
    char bits[96];
    error_register_text(static_cast<std::uint8_t>(x), bits, sizeof bits);
    reg += probe_printf(" (%s)", bits);
  }
  row("error register", reg);
  std::string code = read_text(p.find(0x603F), "0x%04X");
  if (p.value(0x603F, 0, x))
    code += probe_printf(" (%s)", x ? emcy_code_message(static_cast<std::uint16_t>(x)) : "no error");
  row("error code", code);
  std::string lacks;
  for (const std::uint16_t index : probe_optional_objects) {
    const ObjectRead* r = p.find(index);
    if (r && r->result == ObjectRead::Result::absent)
      lacks += probe_printf("%s0x%04X (%s)", lacks.empty() ? "" : ", ", index, object_name(index));
  }
  row("optional",
      lacks.empty() ? "has all the bring-up may write" : "lacks " + lacks + ": skipped at bring-up");
  s += probe_printf("  %-6s %-10s %-7s %-5s %s\n", "PDO", "COB-ID", "enabled", "type",
                    "mapped objects (index:sub/bits)");
  for (const bool receive : {true, false})
    for (std::uint8_t n = 1; n <= 4; ++n) {
      const ProbedPdo d = p.pdo(receive, n);
      const std::string name = probe_printf("%s%u", receive ? "RPDO" : "TPDO", n);
      if (!d.present) {
        s += probe_printf("  %-6s %s\n", name.c_str(), read_text(p.find(d.communication(), 1)).c_str());
        continue;
      }
      std::string map;
      for (std::uint8_t k = 0; k < d.count; ++k)
        map += probe_printf("%s0x%04X:%02X/%u", k ? " " : "", d.entries[k] >> 16, (d.entries[k] >> 8) & 0xFF,
                            d.entries[k] & 0xFF);
      if (!d.count_known)
        map = read_text(p.find(d.mapping(), 0));
      else if (d.count == 0)
        map = "(none)";
      s += probe_printf("  %-6s 0x%08X %-7s %-5s %s\n", name.c_str(), d.cob_id, d.enabled() ? "yes" : "no",
                        d.transmission_known ? std::to_string(d.transmission).c_str() : "?", map.c_str());
    }
  bool fits = false;
  const PdoLayout l = p.layout(fits);
  if (fits) {
    std::string how = probe_printf("RPDO%u / TPDO%u", l.rpdo, l.tpdo);
    if (l.rpdo != 1 || l.tpdo != 1)
      how += " (RPDO1 / TPDO1 cannot hold two objects: give the drive's EDS with --eds)";
    row("bring-up uses", how);
  }
  for (const std::string& reason : p.reasons()) row("UNFIT", reason);
  return s;
}

/// One line: how many nodes, how long, how many ready, unfit and absent.
inline std::string describe_scan(const Prober& prober) {
  int ready = 0, unfit = 0, absent = 0;
  for (const NodeProbe& p : prober.nodes()) {
    const ProbeVerdict v = p.verdict();
    (v == ProbeVerdict::ready ? ready : v == ProbeVerdict::unfit ? unfit : absent) += 1;
  }
  const std::int64_t end = prober.done() ? prober.finished_ns() : prober.started_ns();
  return detail::probe_printf(
      "scan: %zu nodes in %.3f s (SDO timeout %.0f ms), %llu frames sent: %d ready, %d unfit, %d absent\n",
      prober.nodes().size(), (end - prober.started_ns()) * 1e-9, prober.sdo_timeout_ns() * 1e-6,
      static_cast<unsigned long long>(prober.frames_sent()), ready, unfit, absent);
}

}  // namespace serpentine::canopen
