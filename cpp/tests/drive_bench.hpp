#pragma once
// The host side of the drive simulator's tests (test_drive_simulator.cpp,
// test_drive_simulator_faults.cpp): a simulated bus with simulated time and one SDO client per
// node, and the bring-up the tests share.

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/drive_simulator.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"

using namespace serpentine::canopen;

namespace drive_test {

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t s = 1'000'000'000;

// The host side of the tests: a simulated bus, simulated time, one SDO client per node.
class Bench {
 public:
  explicit Bench(const std::vector<DriveConfig>& configs, std::int64_t sdo_timeout = 20 * ms) : net(configs) {
    for (const DriveConfig& c : configs) clients.emplace(c.node_id, SdoClient(c.node_id, sdo_timeout));
    step(0);  // power on: boot-up messages
  }

  DriveNetwork net;
  std::int64_t now = 0;
  std::map<std::uint8_t, SdoClient> clients;
  std::vector<CanFrame> received;         // everything the drives sent, in order
  std::vector<std::int64_t> received_at;  // when the host collected it

  DriveSimulator& drive(std::uint8_t node) { return *net.find(node); }

  /// Time passes by dt; the frames the drives sent come back.
  std::vector<CanFrame> step(std::int64_t dt = ms) {
    now += dt;
    net.tick(now);
    std::vector<CanFrame> frames;
    std::size_t n;
    while ((n = net.collect(now, buffer_)) > 0)
      frames.insert(frames.end(), buffer_.begin(), buffer_.begin() + n);
    for (const CanFrame& f : frames) {
      received.push_back(f);
      received_at.push_back(now);
    }
    return frames;
  }
  void run_for(std::int64_t duration) {
    const std::int64_t end = now + duration;
    while (now < end) step();
  }

  TxStatus send(const CanFrame& frame) { return net.send(frame, now); }

  SdoStatus transfer(SdoClient& client, const CanFrame& request) {
    EXPECT_EQ(send(request), TxStatus::sent);
    while (client.busy()) {
      for (const CanFrame& f : step()) client.receive(f, now);
      client.tick(now);
    }
    return client.status();
  }
  SdoStatus write(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                  std::size_t size) {
    SdoClient& client = clients.at(node);
    CanFrame request;
    EXPECT_EQ(client.download(index, sub, value, size, now, request), SdoStartError::none);
    return transfer(client, request);
  }
  SdoStatus read(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t* value = nullptr) {
    SdoClient& client = clients.at(node);
    CanFrame request;
    EXPECT_EQ(client.upload(index, sub, now, request), SdoStartError::none);
    const SdoStatus status = transfer(client, request);
    if (value) *value = client.value();
    return status;
  }
  std::uint32_t abort_code(std::uint8_t node) { return clients.at(node).abort_code(); }
  DriveState state_over_sdo(std::uint8_t node) {
    std::uint32_t word = 0;
    EXPECT_EQ(read(node, 0x6041, 0, &word), SdoStatus::done);
    return decode_statusword(static_cast<std::uint16_t>(word));
  }

  /// SYNC, then the TPDO1 of `node` from the next step.
  std::optional<DriveFeedback> sync_feedback(std::uint8_t node) {
    send(make_frame(cob::sync, {}));
    std::optional<DriveFeedback> result;
    for (const CanFrame& f : step()) {
      DriveFeedback feedback;
      if (decode_tpdo1(f, feedback) && feedback.node == node) result = feedback;
    }
    return result;
  }

  std::vector<CanFrame> frames_with_id(std::uint32_t id) const {
    std::vector<CanFrame> out;
    for (const CanFrame& f : received)
      if (f.id == id) out.push_back(f);
    return out;
  }
  std::vector<Emcy> emcys(std::uint8_t node) const {
    std::vector<Emcy> out;
    for (const CanFrame& f : received) {
      Emcy e;
      if (decode_emcy(f, e) && e.node == node) out.push_back(e);
    }
    return out;
  }

 private:
  std::array<CanFrame, 64> buffer_{};
};

// The simulator's own tests talk RPDO1 / TPDO1 directly, so their drives start with the map the
// controller writes; the factory map and the PDO rules have tests of their own (PdoConfiguration).
inline DriveConfig drive_config(std::uint8_t node) {
  DriveConfig config;
  config.node_id = node;
  config.pdo_map = PdoMap::serpentine;
  return config;
}

// docs/design.md §9.3 bring-up: parameters by SDO in pre-operational, NMT start, then 0x06 -> 0x07 ->
// 0x0F with the state checked after each.
inline void bring_up(Bench& bench, std::uint8_t node) {
  ASSERT_EQ(bench.write(node, 0x6060, 0, 1, 1), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x6081, 0, 50'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x6083, 0, 100'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x6084, 0, 100'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x607D, 1, static_cast<std::uint32_t>(-200'000), 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x607D, 2, 200'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x607F, 0, 80'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x6065, 0, 1'000, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(node, 0x1017, 0, 10, 2), SdoStatus::done);
  ASSERT_EQ(bench.send(nmt_frame(NmtCommand::start, node)), TxStatus::sent);
  bench.step();
  std::uint16_t previous = 0;
  DriveState state = bench.state_over_sdo(node);
  for (int i = 0; i < 6 && state != DriveState::operation_enabled; ++i) {
    const auto word = controlword_towards_operation_enabled(state, previous);
    ASSERT_TRUE(word.has_value()) << drive_state_name(state);
    ASSERT_EQ(bench.write(node, 0x6040, 0, *word, 2), SdoStatus::done);
    previous = *word;
    const DriveState next = bench.state_over_sdo(node);
    ASSERT_NE(next, state) << "controlword 0x" << std::hex << *word << " left the drive in "
                           << drive_state_name(state);
    state = next;
  }
  ASSERT_EQ(state, DriveState::operation_enabled);
  ASSERT_EQ(bench.drive(node).nmt_state(), NmtState::operational);
}

// Sends a new set-point by RPDO1 and runs the handshake (bit 4 until bit 12, then bit 4 off).
// Returns the time the acknowledge was seen.
inline std::int64_t send_set_point(Bench& bench, std::uint8_t node, std::int32_t target,
                                   std::uint16_t extra_bits = 0) {
  const std::uint16_t enable = controlword::enable_operation | extra_bits;
  EXPECT_EQ(bench.send(rpdo1_frame(node, enable | controlword::new_set_point, target)), TxStatus::sent);
  for (int i = 0; i < 50; ++i) {
    const auto feedback = bench.sync_feedback(node);
    if (feedback && set_point_acknowledged(feedback->statusword)) {
      EXPECT_EQ(bench.send(rpdo1_frame(node, enable, target)), TxStatus::sent);
      return bench.now;
    }
  }
  ADD_FAILURE() << "no set-point acknowledge from node " << int(node);
  return bench.now;
}

// SYNC every 10 ms until target reached; the time it was first seen, or -1.
inline std::int64_t wait_target_reached(Bench& bench, std::uint8_t node, std::int64_t limit,
                                        std::vector<DriveFeedback>* trace = nullptr) {
  const std::int64_t end = bench.now + limit;
  while (bench.now < end) {
    const auto feedback = bench.sync_feedback(node);
    if (feedback) {
      if (trace) trace->push_back(*feedback);
      if (target_reached(feedback->statusword) && !set_point_acknowledged(feedback->statusword))
        return bench.now;
    }
    bench.run_for(9 * ms);
  }
  return -1;
}

}  // namespace drive_test
