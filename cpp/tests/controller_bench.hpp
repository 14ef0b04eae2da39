#pragma once
// The host side of the controller's tests (test_controller*.cpp): plans, drives at a step, an
// observer that records what the controller reports, and a bench that runs controller and
// simulated drives in simulated time.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "plan_fixture.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/plan_file.hpp"

using namespace serpentine;
using namespace serpentine::canopen;

namespace controller_test {

constexpr std::int64_t ms = 1'000'000;

using test::make_plan;

inline const Plan& plan5() {
  static const Plan plan = make_plan(5);
  return plan;
}

// Enough steps to be mid-path for a while in continuous motion (about 1.5 s of it).
inline const Plan& plan30() {
  static const Plan plan = make_plan(30);
  return plan;
}

inline std::vector<DriveConfig> drive_configs(const Plan& plan, int at_step = 0, std::int64_t offset = 0) {
  std::vector<DriveConfig> configs;
  for (int a = 0; a < plan.manipulator.axes(); ++a) {
    DriveConfig c;
    c.node_id = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
    c.initial_position = static_cast<std::int32_t>(plan.target(at_step, a) + offset);
    configs.push_back(c);
  }
  return configs;
}

// Drives with cyclic synchronous position (0x6502 = 0x81) and a continuous configuration.
inline std::vector<DriveConfig> csp_drives(const Plan& plan, int at_step = 0) {
  std::vector<DriveConfig> drives = drive_configs(plan, at_step);
  for (DriveConfig& d : drives) d.supported_modes = 0x1 | operation_mode::csp_supported_bit;
  return drives;
}

inline ControllerConfig continuous_config() {
  ControllerConfig c;
  c.motion = MotionMode::continuous;
  return c;
}

class Recorder : public ControllerObserver {
 public:
  std::function<void(int)> on_step;
  std::vector<int> steps;
  int faults = 0;
  std::vector<DriveNote> notes;
  Recorder() {
    steps.reserve(1024);
    notes.reserve(1024);
  }
  void note(const DriveNote& n) noexcept override {
    if (notes.size() < notes.capacity()) notes.push_back(n);
  }
  std::string notes_text() const {
    std::string all;
    for (const DriveNote& n : notes) {
      char text[256];
      describe_note(n, text, sizeof text);
      all += text;
      all += '\n';
    }
    return all;
  }
  void step_completed(int step, std::int64_t) noexcept override {
    steps.push_back(step);
    if (on_step) on_step(step);
  }
  void fault_raised(const Fault&) noexcept override { ++faults; }
};

// The host loop of the executable, with the bus replaced by the network: receive, tick, flush.
class Bench {
 public:
  Bench(const Plan& plan, ControllerConfig config = {}, std::vector<DriveConfig> drives = {})
      : Bench(set_point_table(plan), drives.empty() ? drive_configs(plan) : drives, config) {}
  Bench(SetPointTable table, const std::vector<DriveConfig>& drives, ControllerConfig config = {})
      : net(drives), controller(std::move(table), config, &recorder) {
    sent.reserve(200000);
  }

  // One 1 ms cycle.
  void cycle() {
    const std::size_t n = net.collect(now, inbox);
    for (std::size_t i = 0; i < n; ++i) {
      if (drop_emcy_from && classify(inbox[i].id).function == CobFunction::emcy &&
          classify(inbox[i].id).node == drop_emcy_from)
        continue;
      controller.receive(inbox[i], now);
      if (after_receive) after_receive(inbox[i]);
    }
    status = controller.tick(now);
    while (controller.tx_pending()) {
      const CanFrame& frame = controller.tx_front();
      if (before_send && !before_send(frame)) {  // lost on the way, as the test wants
        controller.tx_pop(now);
        continue;
      }
      if (net.send(frame, now) == TxStatus::queue_full) {
        controller.tx_blocked(now);
        break;
      }
      if (log) sent.push_back(frame);
      controller.tx_pop(now);
    }
    net.tick(now);
    if (every_cycle) every_cycle();
    now += ms;
  }

  void start() { controller.start(now); }
  // Cycles until the controller is done (or `limit_ms` passes); then lets the drives settle.
  ControllerStatus run(std::int64_t limit_ms = 60'000) {
    if (controller.phase() == ControllerPhase::idle) start();
    for (std::int64_t i = 0; i < limit_ms && status == ControllerStatus::running; ++i) cycle();
    return status;
  }
  bool run_until(const std::function<bool()>& done, std::int64_t limit_ms = 60'000) {
    if (controller.phase() == ControllerPhase::idle) start();
    for (std::int64_t i = 0; i < limit_ms && status == ControllerStatus::running; ++i) {
      if (done()) return true;
      cycle();
    }
    return done();
  }
  // Lets the drives run on without the host (they finish ramps, time out heartbeats).
  void idle_drives(std::int64_t duration_ms) {
    for (std::int64_t i = 0; i < duration_ms; ++i) {
      net.tick(now);
      net.collect(now, inbox);
      now += ms;
    }
  }

  bool all_still() {
    for (std::size_t i = 0; i < net.size(); ++i)
      if (net[i].moving()) return false;
    return true;
  }
  std::vector<std::uint16_t> controlwords_to(std::uint8_t node) const {
    std::vector<std::uint16_t> words;
    for (const CanFrame& f : sent)
      if (f.id == cob::rpdo(1, node)) words.push_back(get_u16(&f.data[0]));
    return words;
  }
  std::string fault_text() const {
    char text[512];
    describe_fault(controller.fault(), text, sizeof text);
    return text;
  }

  Recorder recorder;
  DriveNetwork net;
  Controller controller;
  std::int64_t now = 0;
  ControllerStatus status = ControllerStatus::running;
  std::array<CanFrame, 256> inbox{};
  std::vector<CanFrame> sent;
  bool log = true;
  std::uint8_t drop_emcy_from = 0;
  std::function<bool(const CanFrame&)> before_send;
  std::function<void(const CanFrame&)> after_receive;
  std::function<void()> every_cycle;
};

// The objects of every SDO request sent to `node`, as "IIII:SS " in order.
inline std::string sent_sdo_objects(const Bench& bench, std::uint8_t node) {
  std::string out;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::sdo_rx(node)) {
      char text[16];
      std::snprintf(text, sizeof text, "%04X:%02X ", get_u16(&f.data[1]), f.data[3]);
      out += text;
    }
  return out;
}

}  // namespace controller_test
