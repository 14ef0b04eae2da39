// serpentine-can probe: what is on the bus, and whether each drive can run serpentine. The
// protocol is the sans-IO Prober (serpentine/canopen/probe.hpp); this file only parses the
// options, puts the prober on a bus and prints what it found.

#include "probe_cli.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bus.hpp"
#include "cli.hpp"
#include "runner.hpp"
#include "serpentine/canopen/probe.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::can {

namespace {

constexpr const char* probe_usage_text = R"(usage:
  serpentine-can probe --bus BUS [--plan PLAN | --nodes LIST] [--sdo-timeout-ms MS]

Asks every node (1..127, or the nodes of PLAN, or LIST such as 1-19,25) at once, by SDO upload,
for its identity 0x1018, device type 0x1000, supported drive modes 0x6502, heartbeat producer
0x1017, error register 0x1001 and error code 0x603F, the objects the bring-up needs (0x6040,
0x6041, 0x6060, 0x6061, 0x6064, 0x607A, 0x6081, 0x6083) or may skip (0x607D, 0x607F, 0x6084,
0x605A, 0x6085, 0x1016), and its current PDO maps (0x1400..0x1403 / 0x1600..0x1603, 0x1800..0x1803
/ 0x1A00..0x1A03); prints a table per node that answered and whether it is ready for serpentine.
A node that does not answer 0x1000 within the SDO timeout is absent; the scan takes about one
timeout however many nodes are asked. Nothing is written to any drive.

  BUS               socketcan:IFACE or fd:N (as for run)
  --plan PLAN       the nodes of this plan's manipulator: each must be present and ready
  --nodes LIST      these nodes (1-19,25): each must be present and ready
  --sdo-timeout-ms  how long a node has to answer each request, default 100

exit codes: 0 the scan ran (with --plan / --nodes: every node present and ready), 4 a node of
the plan or list is absent or unfit, 1 invalid plan, 2 usage, 3 bus unavailable or closed
)";

int probe_usage_error(const std::string& message) {
  say("probe: %s", message.c_str());
  std::fputs("run 'serpentine-can probe --help' for usage\n", stderr);
  return exit_code::usage;
}

bool parse_number(const std::string& text, long lo, long hi, long& out) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (errno != 0 || end == text.c_str() || *end != '\0' || v < lo || v > hi) return false;
  out = v;
  return true;
}

}  // namespace

int probe_main(int argc, char** argv) {
  std::string bus_spec, plan_path, node_list;
  long timeout_ms = 100;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(probe_usage_text, stdout);
      return exit_code::ok;
    }
    if (arg != "--bus" && arg != "--plan" && arg != "--nodes" && arg != "--sdo-timeout-ms")
      return probe_usage_error("unknown option or argument '" + arg + "'");
    if (i + 1 >= argc) return probe_usage_error(arg + ": expected a value");
    const std::string value = argv[++i];
    if (arg == "--bus") bus_spec = value;
    if (arg == "--plan") plan_path = value;
    if (arg == "--nodes") node_list = value;
    if (arg == "--sdo-timeout-ms" && !parse_number(value, 1, 60'000, timeout_ms))
      return probe_usage_error("--sdo-timeout-ms " + value + ": expected 1 .. 60000");
  }
  if (bus_spec.empty()) return probe_usage_error("expected --bus BUS");
  if (!plan_path.empty() && !node_list.empty())
    return probe_usage_error("expected --plan or --nodes, not both");

  canopen::ProbeConfig config;
  config.sdo_timeout_ns = timeout_ms * 1'000'000;
  std::vector<int> axis_of(128, -1);
  if (!node_list.empty()) {
    std::string error;
    if (!canopen::parse_node_list(node_list, config.nodes, error))
      return probe_usage_error("--nodes " + error);
  } else if (!plan_path.empty()) {
    std::ifstream in(plan_path, std::ios::binary);
    Plan plan;
    const PlanError e = in ? read_plan(in, plan) : PlanError{0, "file", "cannot open '" + plan_path + "'"};
    if (!e.ok()) {
      say("%s: %s", plan_path.c_str(), e.what().c_str());
      return exit_code::error;
    }
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      const auto node = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
      config.nodes.push_back(node);
      axis_of[node] = a;
    }
  }
  const bool expected = !config.nodes.empty();

  std::string error;
  bool unavailable = false;
  const std::unique_ptr<Bus> bus = open_bus(bus_spec, error, unavailable);
  if (!bus) {
    say("%s", error.c_str());
    return unavailable ? exit_code::bus_unavailable : exit_code::usage;
  }
  canopen::Prober prober(config);
  std::array<BusInput, 256> inputs{};
  std::int64_t now = monotonic_ns();
  prober.start(now);
  while (!prober.tick(now)) {
    while (prober.tx_pending()) {
      const SendResult sent = bus->send(prober.tx_front(), now);
      if (sent == SendResult::failed) {
        say("probe: sending on %s failed: %s", bus->description(), std::strerror(bus->last_errno()));
        return exit_code::bus_unavailable;
      }
      if (sent == SendResult::would_block) break;  // the TX queue is full: the rest next cycle
      prober.tx_pop(now);
    }
    const std::size_t n = bus->receive(inputs.data(), inputs.size(), now);
    for (std::size_t k = 0; k < n; ++k) {
      if (!inputs[k].is_event) {
        prober.receive(inputs[k].frame, now);
      } else if (inputs[k].event == canopen::BusEvent::closed ||
                 inputs[k].event == canopen::BusEvent::io_error) {
        say("probe: the bus %s ended during the scan", bus->description());
        return exit_code::bus_unavailable;
      }
    }
    const timespec cycle{0, 1'000'000};  // not a control loop: 1 ms between looks is plenty
    nanosleep(&cycle, nullptr);
    now = monotonic_ns();
  }

  int missing = 0;
  for (const canopen::NodeProbe& p : prober.nodes()) {
    const canopen::ProbeVerdict v = p.verdict();
    if (v == canopen::ProbeVerdict::absent && !expected) continue;  // a scan lists who answered
    std::string text = canopen::describe_probe(p, prober.sdo_timeout_ns());
    if (axis_of[p.node] >= 0) {  // "node 5" -> "node 5 (axis 4)"
      const std::string node = "node " + std::to_string(p.node);
      text.replace(0, node.size(), node + " (axis " + std::to_string(axis_of[p.node]) + ")");
    }
    std::fputs(text.c_str(), stdout);
    if (expected && v != canopen::ProbeVerdict::ready) ++missing;
  }
  std::fputs(canopen::describe_scan(prober).c_str(), stdout);
  if (missing > 0) {
    say("probe: %d of the %zu %s absent or unfit for serpentine", missing, prober.nodes().size(),
        plan_path.empty() ? "nodes asked are" : "drives of the plan are");
    return exit_code::drive_unfit;
  }
  return exit_code::ok;
}

}  // namespace serpentine::can
