// serpentine-can probe: what is on the bus, and whether each drive can run serpentine. The
// protocol is the sans-IO Prober (serpentine/canopen/probe.hpp); this file only parses the
// options, puts the prober on a bus and prints what it found.

#include "probe_cli.hpp"

#include <time.h>

#include <CLI/CLI.hpp>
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

struct ProbeOptions {
  std::string bus, plan, nodes;
  long sdo_timeout_ms = 100;
  std::vector<std::uint8_t> node_ids;  ///< --nodes, parsed
};

int command_probe(const ProbeOptions& o) {
  const std::string &bus_spec = o.bus, &plan_path = o.plan, &node_list = o.nodes;
  canopen::ProbeConfig config;
  config.sdo_timeout_ns = o.sdo_timeout_ms * 1'000'000;
  std::vector<int> axis_of(128, -1);
  if (!node_list.empty()) {
    config.nodes = o.node_ids;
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

}  // namespace

void add_probe_command(CLI::App& app, Command& chosen) {
  CLI::App* probe = app.add_subcommand(
      "probe",
      "what is on the bus: each node's identity, modes, PDO maps and heartbeat, and whether it can "
      "run serpentine (exit 0: the scan ran and, with --plan / --nodes, every node is present and "
      "ready; 4: a node of the plan or list is absent or unfit)");
  auto o = std::make_shared<ProbeOptions>();
  probe->add_option("--bus", o->bus, "socketcan:IFACE or fd:N, as for run")->type_name("BUS")->required();
  CLI::Option* plan = probe
                          ->add_option("--plan", o->plan,
                                       "the nodes of this plan's manipulator: each must be present and ready")
                          ->type_name("PLAN");
  probe->add_option("--nodes", o->nodes, "these nodes (1-19,25): each must be present and ready")
      ->type_name("LIST")
      ->excludes(plan);
  probe
      ->add_option("--sdo-timeout-ms", o->sdo_timeout_ms,
                   "how long a node has to answer each request, default 100")
      ->type_name("MS")
      ->check(whole_number(1, 60'000));
  probe->callback([&chosen, o] {
    std::string error;
    if (!o->nodes.empty() && !canopen::parse_node_list(o->nodes, o->node_ids, error))
      throw UsageError("probe: --nodes " + error);
    chosen = [o] { return command_probe(*o); };
  });
}

}  // namespace serpentine::can
