// The controller's windows from both sides and at their edges, against drives that lie: a
// drive that reports "target reached" while short of (or past) its target by more than the
// target window must not complete the step (it overruns, on time); at the edge of the window
// it does. The same for the start window, and every class of EMCY code leads to its fault.

#include <gtest/gtest.h>

#include <array>
#include <functional>

#include "plan_fixture.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"

using namespace serpentine;
using namespace serpentine::canopen;

namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr int lying_axis = 4;

const Plan& plan3() {
  static const Plan plan = test::make_plan(3);
  return plan;
}

class Steps : public ControllerObserver {
 public:
  std::vector<int> completed;
  void step_completed(int step, std::int64_t) noexcept override { completed.push_back(step); }
};

/// The drives of the plan at its start (axis `lying_axis` `start_offset` counts off), the
/// controller, and the 1 ms host loop of the executable.
struct Loop {
  Steps steps;
  DriveNetwork net;
  Controller controller;
  std::int64_t now = 0;
  ControllerStatus status = ControllerStatus::running;
  std::array<CanFrame, 256> inbox{};

  Loop(const Plan& plan, const ControllerConfig& config, std::int64_t start_offset = 0)
      : net(drives(plan, start_offset)), controller(set_point_table(plan), config, &steps) {}

  static std::vector<DriveConfig> drives(const Plan& plan, std::int64_t start_offset) {
    std::vector<DriveConfig> configs;
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      DriveConfig c;
      c.node_id = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
      c.initial_position =
          static_cast<std::int32_t>(plan.target(0, a) + (a == lying_axis ? start_offset : 0));
      // A drive whose idea of "reached" is far wider than the controller's, and no following
      // error monitoring: it reports target reached wherever the injected lag leaves it.
      c.position_window = 1000;
      c.following_error_window = 0xFFFFFFFFu;
      configs.push_back(c);
    }
    return configs;
  }

  void cycle() {
    const std::size_t n = net.collect(now, inbox);
    for (std::size_t i = 0; i < n; ++i) controller.receive(inbox[i], now);
    status = controller.tick(now);
    while (controller.tx_pending()) {
      if (net.send(controller.tx_front(), now) == TxStatus::queue_full) {
        controller.tx_blocked(now);
        break;
      }
      controller.tx_pop(now);
    }
    net.tick(now);
    now += ms;
  }
  bool run_until(const std::function<bool()>& done, std::int64_t limit_ms = 30'000) {
    if (controller.phase() == ControllerPhase::idle) controller.start(now);
    for (std::int64_t i = 0; i < limit_ms && status == ControllerStatus::running && !done(); ++i) cycle();
    return done();
  }
  ControllerStatus run() {
    run_until([] { return false; });
    return status;
  }
  bool moving_in_step(int k) {
    return run_until([&] { return controller.step() == k && controller.phase() == ControllerPhase::moving; });
  }
  std::string fault_text() const {
    char text[512];
    describe_fault(controller.fault(), text, sizeof text);
    return text;
  }
};

}  // namespace

// Mid-move of step 1 the lying drive's actual position is made to trail (lag > 0) or lead
// (lag < 0) its demand by `lag` counts; it still reports target reached at the end. Done only
// when |lag| <= target_window; otherwise a step overrun of that axis, raised when the step's
// budget runs out and not before.
TEST(ControllerWindow, TargetWindowFromBothSidesAndAtItsEdge) {
  const Plan& plan = plan3();
  for (const std::int32_t window : {0, 10, 37})
    for (const std::int32_t lag : {-(window + 1), -window, 0, window, window + 1}) {
      SCOPED_TRACE(testing::Message() << "window " << window << " lag " << lag);
      ControllerConfig config;
      config.target_window = window;
      config.last_step = 1;
      Loop loop(plan, config);
      ASSERT_TRUE(loop.moving_in_step(1)) << loop.fault_text();
      for (int i = 0; i < 5; ++i) loop.cycle();
      loop.net[lying_axis].raise_following_error(lag);
      const ControllerStatus status = loop.run();
      if (std::abs(lag) <= window) {
        EXPECT_EQ(status, ControllerStatus::completed) << loop.fault_text();
        EXPECT_EQ(loop.steps.completed, (std::vector<int>{0, 1}));
        continue;
      }
      ASSERT_EQ(status, ControllerStatus::stopped);
      const Fault& f = loop.controller.fault();
      EXPECT_EQ(f.kind, FaultClass::step_overrun) << loop.fault_text();
      EXPECT_EQ(f.axis, lying_axis) << loop.fault_text();
      EXPECT_EQ(f.step, 1);
      EXPECT_EQ(f.expected - f.value, lag) << loop.fault_text();  // where it stood: lag off
      EXPECT_EQ(loop.steps.completed, (std::vector<int>{0}));
      const double budget_s =
          plan.duration[1] * (1.0 + config.step_margin_fraction) + plan.limits.end_tolerance;
      const std::int64_t budget_ns = static_cast<std::int64_t>(budget_s * 1e9) + config.step_margin_ns;
      EXPECT_GT(f.elapsed_ns, budget_ns) << "overrun reported before the step's budget ran out";
      EXPECT_LE(f.elapsed_ns, budget_ns + 2 * ms) << "overrun reported late";
    }
}

// Without an approach move, every drive must already be within start_window of step 0.
TEST(ControllerWindow, StartWindowFromBothSidesAndAtItsEdge) {
  const Plan& plan = plan3();
  for (const std::int32_t window : {0, 10})
    for (const std::int64_t offset : {-(window + 1), -window, window, window + 1}) {
      SCOPED_TRACE(testing::Message() << "start window " << window << " offset " << offset);
      ControllerConfig config;
      config.start_window = window;
      config.target_window = 1000;  // the start is judged by the start window only
      config.last_step = 0;
      Loop loop(plan, config, offset);
      const ControllerStatus status = loop.run();
      if (std::abs(offset) <= window) {
        EXPECT_EQ(status, ControllerStatus::completed) << loop.fault_text();
      } else {
        ASSERT_EQ(status, ControllerStatus::stopped);
        EXPECT_EQ(loop.controller.fault().kind, FaultClass::start_mismatch) << loop.fault_text();
        EXPECT_EQ(loop.controller.fault().axis, lying_axis);
        EXPECT_TRUE(loop.steps.completed.empty());
      }
    }
}

// Every class of EMCY error code during a move: 0x0000 (error reset) is no fault, 0x8611 is a
// following error, every other code (the generic 0x1000 included) an EMCY fault of that axis.
TEST(ControllerWindow, EveryEmcyCodeClassLeadsToItsFault) {
  const Plan& plan = plan3();
  const std::uint8_t node = static_cast<std::uint8_t>(plan.manipulator.node_id[lying_axis]);
  for (const std::uint16_t code : {0x0000, 0x1000, 0x2310, 0x3210, 0x4210, 0x5000, 0x6100, 0x7000, 0x8110,
                                   0x8130, 0x8611, 0x8612, 0x9000, 0xFF00}) {
    SCOPED_TRACE(testing::Message() << "EMCY 0x" << std::hex << code);
    ControllerConfig config;
    config.last_step = 1;
    Loop loop(plan, config);
    ASSERT_TRUE(loop.moving_in_step(1)) << loop.fault_text();
    loop.controller.receive(emcy_frame(node, code, error_register_bits(code)), loop.now);
    const ControllerStatus status = loop.run();
    if (code == emcy_code::error_reset) {
      EXPECT_EQ(status, ControllerStatus::completed) << loop.fault_text();
      continue;
    }
    ASSERT_EQ(status, ControllerStatus::stopped);
    const Fault& f = loop.controller.fault();
    EXPECT_EQ(f.kind, code == emcy_code::following_error ? FaultClass::following_error : FaultClass::emcy)
        << loop.fault_text();
    EXPECT_EQ(f.axis, lying_axis);
    EXPECT_EQ(f.code, code);
  }
}
