// The bus prober (probe.hpp) against simulated CiA 402 drives, in simulated time.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/probe.hpp"

namespace co = serpentine::canopen;

namespace {

constexpr std::int64_t ms = 1'000'000;

// The executable's cycle: send what is queued, let the drives run, take their answers, tick;
// 1 ms later. Returns the simulated time the scan took.
std::int64_t run(co::Prober& prober, co::DriveNetwork& net, std::int64_t limit_ns = 10'000 * ms) {
  std::int64_t now = 0;
  prober.start(now);
  std::array<co::CanFrame, 256> answers{};
  while (!prober.tick(now) && now < limit_ns) {
    while (prober.tx_pending()) {
      net.send(prober.tx_front(), now);
      prober.tx_pop(now);
    }
    net.tick(now);
    std::size_t n;
    while ((n = net.collect(now, answers)) > 0)
      for (std::size_t i = 0; i < n; ++i) prober.receive(answers[i], now);
    now += ms;
  }
  EXPECT_TRUE(prober.done()) << "the scan did not end within " << limit_ns / ms << " ms";
  return prober.finished_ns() - prober.started_ns();
}

co::DriveConfig drive(std::uint8_t node) {
  co::DriveConfig c;
  c.node_id = node;
  return c;
}

bool contains(const std::vector<std::string>& lines, const std::string& text) {
  for (const std::string& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(Probe, AWholeBusScanTakesAboutOneSdoTimeoutNot127) {
  auto net = co::DriveNetwork::consecutive(1, 19);
  co::Prober prober(co::ProbeConfig{});  // nodes 1..127
  const std::int64_t took = run(prober, net);
  ASSERT_EQ(prober.nodes().size(), 127u);
  int ready = 0, absent = 0;
  for (const co::NodeProbe& p : prober.nodes()) {
    const co::ProbeVerdict v = p.verdict();
    if (p.node <= 19) {
      EXPECT_EQ(v, co::ProbeVerdict::ready) << co::describe_probe(p);
      ++ready;
    } else {
      EXPECT_EQ(v, co::ProbeVerdict::absent) << int(p.node);
      EXPECT_EQ(p.reads.size(), 1u) << "an absent node is asked nothing after 0x1000";
      EXPECT_EQ(p.finished_ns, co::SdoClient::default_timeout_ns);
      ++absent;
    }
  }
  EXPECT_EQ(ready, 19);
  EXPECT_EQ(absent, 108);
  // In parallel: the present drives' ~70 round trips of 1 ms overlap the absent nodes' timeout.
  EXPECT_LT(took, 2 * co::SdoClient::default_timeout_ns) << took / ms << " ms";
  std::printf("scan of 1..127 with 19 drives: %.0f ms simulated\n", took * 1e-6);
  const std::string summary = co::describe_scan(prober);
  EXPECT_NE(summary.find("127 nodes"), std::string::npos) << summary;
  EXPECT_NE(summary.find("19 ready, 0 unfit, 108 absent"), std::string::npos) << summary;
}

TEST(Probe, ReadsIdentityModesHeartbeatErrorsAndTheFactoryPdoMaps) {
  co::DriveConfig c = drive(5);
  c.identity = {0x000001A3, 0x00AB0860, 0x00020003, 0x12345678};
  c.heartbeat_producer_ms = 0;
  c.supported_modes = 0x81;  // PP and CSP
  co::DriveNetwork net({c});
  co::Prober prober(co::ProbeConfig{{5}, 100 * ms});
  run(prober, net);
  const co::NodeProbe& p = *prober.node(5);
  std::uint32_t v = 0;
  ASSERT_TRUE(p.value(0x1018, 1, v));
  EXPECT_EQ(v, 0x000001A3u);
  ASSERT_TRUE(p.value(0x1018, 4, v));
  EXPECT_EQ(v, 0x12345678u);
  ASSERT_TRUE(p.value(0x1000, 0, v));
  EXPECT_EQ(v, 0x00020192u);
  // The factory map (drive_pdos.hpp): RPDO1 = controlword only, TPDO3 = statusword + position, off.
  const co::ProbedPdo r1 = p.pdo(true, 1);
  EXPECT_TRUE(r1.enabled());
  EXPECT_EQ(r1.cob_id, 0x205u);
  EXPECT_EQ(r1.transmission, 255);
  ASSERT_EQ(r1.count, 1);
  EXPECT_EQ(r1.entries[0], 0x60400010u);
  const co::ProbedPdo t3 = p.pdo(false, 3);
  EXPECT_TRUE(t3.present);
  EXPECT_FALSE(t3.enabled());
  EXPECT_EQ(t3.cob_id, 0x80000385u);
  ASSERT_EQ(t3.count, 2);
  EXPECT_EQ(t3.entries[1], 0x60640020u);
  EXPECT_FALSE(p.pdo(true, 4).enabled());
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::ready);
  const std::string text = co::describe_probe(p);
  for (const char* expected :
       {"node 5: ready for serpentine",
        "vendor-ID        0x000001A3\n  product code     0x00AB0860\n  revision         0x00020003\n  serial "
        "number    0x12345678\n",
        "0x00020192 (CiA 402 drive)",
        "0x00000081 (PP, CSP; profile position yes, cyclic synchronous position yes)",
        "heartbeat        0 ms (off)", "error register   0x00 (none)", "error code       0x0000 (no error)",
        "RPDO1  0x00000205 yes     255   0x6040:00/16",
        "TPDO3  0x80000385 no      1     0x6041:00/16 0x6064:00/32", "bring-up uses    RPDO1 / TPDO1"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
}

TEST(Probe, AnAbsentOptionalObjectIsReportedNotFatal) {
  co::DriveConfig c = drive(3);
  c.absent_objects = {0x607F, 0x605A, 0x1016, 0x603F};
  co::DriveNetwork net({c});
  co::Prober prober(co::ProbeConfig{{3}, 100 * ms});
  run(prober, net);
  const co::NodeProbe& p = *prober.node(3);
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::ready) << co::describe_probe(p);
  ASSERT_NE(p.find(0x607F), nullptr);
  EXPECT_EQ(p.find(0x607F)->result, co::ObjectRead::Result::absent);
  const std::string text = co::describe_probe(p);
  EXPECT_NE(
      text.find("lacks 0x607F (max profile velocity), 0x605A (quick stop option code), 0x1016 (consumer "
                "heartbeat time): skipped at bring-up"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("error code       absent"), std::string::npos) << text;
}

TEST(Probe, EveryOptionalObjectOfTheBringUpIsAsked) {
  co::DriveConfig c = drive(4);
  c.absent_objects = {0x6007, 0x6067};  // abort connection option, position window
  co::DriveNetwork net({c});
  co::Prober prober(co::ProbeConfig{{4}, 100 * ms});
  run(prober, net);
  const co::NodeProbe& p = *prober.node(4);
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::ready) << co::describe_probe(p);
  EXPECT_NE(co::describe_probe(p).find("lacks 0x6007 (abort connection option code), 0x6067 (position "
                                       "window): skipped at bring-up"),
            std::string::npos)
      << co::describe_probe(p);
}

TEST(Probe, ADriveWithoutProfilePositionOrARequiredObjectIsUnfit) {
  co::DriveConfig csp_only = drive(1), no_target = drive(2), not_402 = drive(3);
  csp_only.supported_modes = 0x80;
  no_target.absent_objects = {0x607A};
  not_402.device_type = 0x00000191;
  co::DriveNetwork net({csp_only, no_target, not_402});
  co::Prober prober(co::ProbeConfig{{1, 2, 3, 4}, 100 * ms});
  run(prober, net);
  const auto& csp = *prober.node(1);
  EXPECT_EQ(csp.verdict(), co::ProbeVerdict::unfit);
  EXPECT_TRUE(contains(csp.reasons(), "no profile position mode (0x6502 = 0x00000080: CSP)"))
      << co::describe_probe(csp);
  const auto& target = *prober.node(2);
  EXPECT_EQ(target.verdict(), co::ProbeVerdict::unfit);
  ASSERT_EQ(target.reasons().size(), 1u) << co::describe_probe(target);
  EXPECT_EQ(target.reasons()[0], "lacks 0x607A (target position)");
  EXPECT_TRUE(contains(prober.node(3)->reasons(), "device type 0x00000191 is profile 401, not CiA 402"));
  EXPECT_EQ(prober.node(4)->verdict(), co::ProbeVerdict::absent);
  EXPECT_NE(co::describe_probe(*prober.node(2)).find("UNFIT            lacks 0x607A"), std::string::npos);
  EXPECT_EQ(co::describe_probe(*prober.node(4)), "node 4: absent (no answer to 0x1000 within 100 ms)\n");
  EXPECT_NE(co::describe_scan(prober).find("0 ready, 3 unfit, 1 absent"), std::string::npos);
}

TEST(Probe, TheTimeoutCountsFromTheSendNotFromTheQueue) {
  auto net = co::DriveNetwork::consecutive(1, 2);
  co::Prober prober(co::ProbeConfig{{1, 2}, 100 * ms});
  prober.start(0);
  ASSERT_EQ(prober.tx_size(), 2u);
  // The TX queue was stuck for 500 ms: nothing was asked yet, so nobody timed out.
  EXPECT_FALSE(prober.tick(500 * ms));
  EXPECT_EQ(prober.node(1)->reads.size(), 0u);
  const std::int64_t sent = 500 * ms;
  prober.tx_pop(sent);
  EXPECT_FALSE(prober.tick(sent + 99 * ms));
  EXPECT_TRUE(prober.node(1)->reads.empty());
  prober.tick(sent + 100 * ms);
  ASSERT_EQ(prober.node(1)->reads.size(), 1u);
  EXPECT_EQ(prober.node(1)->reads[0].result, co::ObjectRead::Result::no_answer);
  // The client's abort goes out so the server drops the transfer: 0x80, 0x05040000.
  ASSERT_TRUE(prober.tx_pending());
  const co::CanFrame& abort = prober.tx_front();
  EXPECT_EQ(abort.id, 0x602u);  // node 2's request is still first, then node 1's abort
  (void)net;
}

TEST(Probe, AnObjectThatDoesNotAnswerIsReportedAndTheScanGoesOn) {
  auto net = co::DriveNetwork::consecutive(7, 1);
  co::Prober prober(co::ProbeConfig{{7}, 50 * ms});
  std::int64_t now = 0;
  prober.start(now);
  std::array<co::CanFrame, 64> answers{};
  int requests = 0;
  while (!prober.tick(now) && now < 5000 * ms) {
    while (prober.tx_pending()) {
      const co::CanFrame f = prober.tx_front();
      // The third request (0x1018:1) is lost on the bus.
      const bool lost = f.data[0] != 0x80 && ++requests == 3;
      if (!lost) net.send(f, now);
      prober.tx_pop(now);
    }
    net.tick(now);
    std::size_t n;
    while ((n = net.collect(now, answers)) > 0)
      for (std::size_t i = 0; i < n; ++i) prober.receive(answers[i], now);
    now += ms;
  }
  const co::NodeProbe& p = *prober.node(7);
  ASSERT_NE(p.find(0x1018, 1), nullptr);
  EXPECT_EQ(p.find(0x1018, 1)->result, co::ObjectRead::Result::no_answer);
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::ready);  // identity is reported, not required
  EXPECT_NE(co::describe_probe(p).find("vendor-ID        no answer\n  product code     0x53494D01\n"),
            std::string::npos)
      << co::describe_probe(p);
  EXPECT_TRUE(p.find(0x1A03, 0) != nullptr) << "the scan went on to the last PDO";
}

TEST(Probe, TheMapsTellWhichPdosTheBringUpWouldTake) {
  // A drive whose RPDO1 / TPDO1 maps have one sub-index only (as the Technosoft ISD860's):
  // made here from the reads directly, as the probe's layout is fit_pdo_layout's.
  co::NodeProbe p;
  p.node = 9;
  p.answered = true;
  const auto value = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
    co::ObjectRead r;
    r.index = index, r.sub = sub, r.result = co::ObjectRead::Result::value, r.value = v, r.size = 4;
    p.reads.push_back(r);
  };
  const auto absent = [&](std::uint16_t index, std::uint8_t sub) {
    co::ObjectRead r;
    r.index = index, r.sub = sub, r.result = co::ObjectRead::Result::absent, r.abort_code = 0x06090011;
    p.reads.push_back(r);
  };
  value(0x1000, 0, 0x00020192);
  for (const std::uint16_t index : co::probe_required_objects)
    if (index != 0x1000) value(index, 0, 0);
  for (std::uint16_t n = 0; n < 4; ++n) {
    for (const std::uint16_t base : {0x1400, 0x1800}) {
      value(static_cast<std::uint16_t>(base + n), 1, 0x200u + n);
      value(static_cast<std::uint16_t>(base + n), 2, 255);
      const auto mapping = static_cast<std::uint16_t>(base + 0x200 + n);
      value(mapping, 0, 1);
      value(mapping, 1, 0x60400010);
      if (n < 2)
        absent(mapping, 2);
      else
        value(mapping, 2, 0);
    }
  }
  bool fits = false;
  const co::PdoLayout l = p.layout(fits);
  EXPECT_TRUE(fits);
  EXPECT_EQ(l.rpdo, 3);
  EXPECT_EQ(l.tpdo, 3);
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::ready);
  EXPECT_NE(co::describe_probe(p).find(
                "RPDO3 / TPDO3 (RPDO1 / TPDO1 cannot hold two objects: give the drive's EDS"),
            std::string::npos);
  p.reads.erase(
      std::remove_if(p.reads.begin(), p.reads.end(),
                     [](const co::ObjectRead& r) { return r.index >= 0x1A02 && r.index <= 0x1A03; }),
      p.reads.end());
  EXPECT_EQ(p.verdict(), co::ProbeVerdict::unfit);
  EXPECT_TRUE(contains(p.reasons(), "no RPDO and TPDO whose maps hold two objects"));
}

TEST(Probe, BadNodeListsAreRefusedWithWords) {
  EXPECT_THROW(co::Prober(co::ProbeConfig{{0}, 100 * ms}), std::invalid_argument);
  EXPECT_THROW(co::Prober(co::ProbeConfig{{128}, 100 * ms}), std::invalid_argument);
  try {
    co::Prober(co::ProbeConfig{{3, 4, 3}, 100 * ms});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "node 3 appears twice");
  }
  EXPECT_THROW(co::Prober(co::ProbeConfig{{1}, 0}), std::invalid_argument);
}

TEST(Probe, ABusOf127DrivesIsReadInParallel) {
  auto net = co::DriveNetwork::consecutive(1, 127);
  co::Prober prober(co::ProbeConfig{});
  const std::int64_t took = run(prober, net);
  for (const co::NodeProbe& p : prober.nodes())
    ASSERT_EQ(p.verdict(), co::ProbeVerdict::ready) << int(p.node);
  // One request per node per round trip (1 ms here): the same time as one drive takes alone.
  auto one = co::DriveNetwork::consecutive(1, 1);
  co::Prober single(co::ProbeConfig{{1}, co::SdoClient::default_timeout_ns});
  EXPECT_EQ(took, run(single, one));
  std::printf("scan of 127 drives: %.0f ms simulated, %llu frames sent\n", took * 1e-6,
              static_cast<unsigned long long>(prober.frames_sent()));
}

TEST(Probe, NodeListsAreReadWithWords) {
  std::vector<std::uint8_t> nodes;
  std::string error;
  ASSERT_TRUE(co::parse_node_list("1-3,7,10-11", nodes, error)) << error;
  EXPECT_EQ(nodes, (std::vector<std::uint8_t>{1, 2, 3, 7, 10, 11}));
  for (const char* bad : {"", "0", "128", "3-1", "1,,2", "a", "1-", "-5", "1-3,2"}) {
    EXPECT_FALSE(co::parse_node_list(bad, nodes, error)) << bad;
    EXPECT_FALSE(error.empty());
  }
  co::parse_node_list("1-3,2", nodes, error);
  EXPECT_EQ(error, "node 2 appears twice in '1-3,2'");
  co::parse_node_list("5,0-3", nodes, error);
  EXPECT_EQ(error, "'0-3' in '5,0-3': expected a node id 1..127 or a range FIRST-LAST");
}
