// Cyclic synchronous position in the drive simulator (drive_simulator_csp.hpp): the mode is
// refused where 0x6502 lacks it; set-points are interpolated over 0x60C2; the velocity cap
// leaves a lag that becomes a following error; quick stop ramps down from the CSP velocity;
// the stream's set-points come out as the drive's motion.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "plan_fixture.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/drive_simulator.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"
#include "serpentine/setpoint_stream.hpp"

using namespace serpentine::canopen;

namespace {

constexpr std::int64_t ms = 1'000'000;

struct Drive {
  DriveSimulator sim;
  std::int64_t now = 0;
  explicit Drive(DriveConfig config) : sim(config) { sim.tick(0); }
  // An expedited download; the abort code, 0 on success.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::size_t bytes) {
    sim.receive(sdo_download_request(sim.node_id(), index, sub, value, bytes), now);
    CanFrame out[DriveSimulator::outbox_capacity];
    const std::size_t n = sim.collect(now, out, DriveSimulator::outbox_capacity);
    std::uint32_t abort = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (out[k].id == 0x580u + sim.node_id() && out[k].data[0] == 0x80) abort = get_le(&out[k].data[4], 4);
    return abort;
  }
  void step(std::int64_t dt) { sim.tick(now += dt); }
  void enable_csp() {
    sim.receive(nmt_frame(NmtCommand::start, sim.node_id()), now);
    ASSERT_EQ(write(0x6060, 0, 8, 1), 0u);
    for (const std::uint16_t word : {0x06, 0x07, 0x0F}) ASSERT_EQ(write(0x6040, 0, word, 2), 0u);
    ASSERT_EQ(sim.drive_state(), DriveState::operation_enabled);
  }
};

DriveConfig csp_drive() {
  DriveConfig c;
  c.supported_modes = 0x1 | operation_mode::csp_supported_bit;
  c.max_profile_velocity = 50'000;
  c.following_error_window = 200;
  c.quick_stop_deceleration = 200'000;
  return c;
}

TEST(DriveSimulatorCsp, RefusedWithoutTheModeBitAndItsObjectsAreThere) {
  Drive plain{DriveConfig{}};
  plain.sim.receive(nmt_frame(NmtCommand::start, 1), 0);
  EXPECT_EQ(plain.write(0x6060, 0, 8, 1), sdo_abort::value_range);
  Drive csp{csp_drive()};
  EXPECT_EQ(csp.write(0x6060, 0, 8, 1), 0u);
  EXPECT_EQ(csp.write(0x60C2, 1, 10, 1), 0u);
  EXPECT_EQ(csp.write(0x60C2, 2, static_cast<std::uint8_t>(-3), 1), 0u);
  EXPECT_EQ(csp.write(0x60C2, 1, 0, 1), sdo_abort::value_too_low);
  EXPECT_EQ(csp.write(0x60C2, 2, 3, 1), sdo_abort::value_range);
}

TEST(DriveSimulatorCsp, InterpolatesEachSetPointOverThePeriod) {
  Drive d{csp_drive()};
  d.enable_csp();
  ASSERT_EQ(d.write(0x60C2, 1, 4, 1), 0u);  // 4 ms
  EXPECT_TRUE(d.sim.statusword() & statusword::set_point_acknowledge) << "bit 12: follows the command";
  ASSERT_EQ(d.write(0x607A, 0, 100, 4), 0u);
  d.step(1 * ms);
  EXPECT_NEAR(d.sim.demand_position(), 25.0, 1e-9);
  EXPECT_NEAR(d.sim.demand_velocity(), 25'000.0, 1e-6);
  d.step(3 * ms);
  EXPECT_EQ(d.sim.position_actual(), 100);
  EXPECT_FALSE(d.sim.moving());
  EXPECT_FALSE(d.sim.statusword() & statusword::following_error);
}

TEST(DriveSimulatorCsp, TooFastASetPointLeavesALagThatBecomesAFollowingError) {
  Drive d{csp_drive()};
  d.enable_csp();  // 1 ms period, 50000 counts/s at most: 50 counts per period
  std::int32_t target = 0;
  for (int k = 0; k < 3; ++k) {  // 40 counts a period: within the velocity
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);
    d.step(1 * ms);
  }
  EXPECT_FALSE(d.sim.statusword() & statusword::following_error);
  for (int k = 0; k < 10 && !(d.sim.statusword() & statusword::following_error); ++k) {
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 200), 4), 0u);  // 4x too fast
    d.step(1 * ms);
  }
  EXPECT_TRUE(d.sim.statusword() & statusword::following_error);
  EXPECT_GT(d.sim.counters().emcys, 0u);
}

TEST(DriveSimulatorCsp, QuickStopRampsDownFromTheCspVelocity) {
  Drive d{csp_drive()};
  d.enable_csp();
  std::int32_t target = 0;
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);  // 40000 counts/s
    d.step(1 * ms);
  }
  ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);
  d.step(ms / 2);
  const double v = d.sim.demand_velocity(), p = d.sim.demand_position();
  EXPECT_NEAR(v, 40'000.0, 1e-6);
  ASSERT_EQ(d.write(0x6040, 0, 0x02, 2), 0u);  // quick stop
  EXPECT_EQ(d.sim.drive_state(), DriveState::quick_stop_active);
  d.step(ms / 10);
  EXPECT_NEAR(d.sim.demand_velocity(), v - 200'000.0 * 1e-4, 1.0) << "a ramp, not a jump";
  for (int k = 0; k < 400; ++k) d.step(1 * ms);
  EXPECT_NEAR(d.sim.demand_position(), p + v * v / (2 * 200'000.0), 1.0);
  EXPECT_EQ(d.sim.demand_velocity(), 0.0);
}

TEST(DriveSimulatorCsp, HaltRampsDownWithTheProfileDecelerationAndIgnoresSetPoints) {
  Drive d{csp_drive()};
  d.enable_csp();
  ASSERT_EQ(d.write(0x6084, 0, 100'000, 4), 0u);
  std::int32_t target = 0;
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);  // 40000 counts/s
    d.step(1 * ms);
  }
  ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);
  d.step(ms / 2);
  const double v = d.sim.demand_velocity(), p = d.sim.demand_position();
  ASSERT_EQ(d.write(0x6040, 0, 0x10F, 2), 0u);  // halt
  EXPECT_EQ(d.sim.drive_state(), DriveState::operation_enabled);
  d.step(ms / 10);
  EXPECT_NEAR(d.sim.demand_velocity(), v - 100'000.0 * 1e-4, 1.0) << "a ramp with 0x6084, not a jump";
  for (int k = 0; k < 600; ++k) {
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(target += 40), 4), 0u);  // ignored
    d.step(1 * ms);
  }
  EXPECT_NEAR(d.sim.demand_position(), p + v * v / (2 * 100'000.0), 1.0);
  EXPECT_EQ(d.sim.demand_velocity(), 0.0);
  EXPECT_TRUE(d.sim.statusword() & statusword::target_reached) << "bit 10: halted and still";
  EXPECT_FALSE(d.sim.statusword() & statusword::following_error);
  // Released: CSP takes set-points again, from where the halt left the axis.
  const std::int32_t at = d.sim.position_actual();
  ASSERT_EQ(d.write(0x6040, 0, 0x0F, 2), 0u);
  ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(at + 30), 4), 0u);
  d.step(1 * ms);
  EXPECT_EQ(d.sim.position_actual(), at + 30);
}

// The stream's set-points, one per 1 ms SYNC, become the drive's motion: velocity-continuous,
// at rest on the last waypoint, never a following error.
TEST(DriveSimulatorCsp, FollowsASetPointStreamWithoutError) {
  Drive d{csp_drive()};
  d.enable_csp();
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(1, 40'000), a = Eigen::VectorXd::Constant(1, 200'000);
  serpentine::SetpointStream stream(v, a, Eigen::VectorXd::Zero(1), {1e-3, 16, 16, 0.97});
  for (const double w : {2000.0, 5000.0, 4000.0, 9000.0}) stream.push(Eigen::VectorXd::Constant(1, w));
  stream.end();
  Eigen::VectorXd p(1), vel(1);
  double last_velocity = 0.0;
  for (int k = 0; k < 2000; ++k) {
    stream.next(p, vel);
    ASSERT_EQ(d.write(0x607A, 0, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(p[0]))), 4),
              0u);
    d.step(ms / 2);
    // Mid-period the drive runs at the mean velocity of the period: no jump beyond A dt.
    EXPECT_LE(std::abs(d.sim.demand_velocity() - last_velocity), 200'000 * 1e-3 + 2000.0) << "period " << k;
    last_velocity = d.sim.demand_velocity();
    d.step(ms / 2);
    EXPECT_FALSE(d.sim.statusword() & statusword::following_error) << "period " << k;
  }
  EXPECT_EQ(d.sim.position_actual(), 9000);
}

}  // namespace

namespace {

// A plan's set-points through the stream, one 0x607A per 1 ms SYNC to each of the 19 simulated
// CSP drives: every drive ends on its last target with no following error, and no drive ever
// runs faster than its limit (plus the one count per period that whole counts may add).
TEST(DriveSimulatorCsp, NineteenDrivesRunAPlanContinuously) {
  const serpentine::Plan plan = serpentine::test::make_plan(40);
  const int axes = static_cast<int>(plan.target.cols());
  std::vector<std::unique_ptr<Drive>> drives;
  for (int i = 0; i < axes; ++i) {
    DriveConfig c = csp_drive();
    c.node_id = static_cast<std::uint8_t>(i + 1);
    c.initial_position = static_cast<std::int32_t>(plan.target(0, i));
    c.max_profile_velocity = static_cast<std::uint32_t>(plan.limits.max_velocity[i]);
    drives.push_back(std::make_unique<Drive>(c));
    drives.back()->enable_csp();
  }
  const Eigen::MatrixXd w = plan.target.cast<double>().transpose();
  serpentine::SetpointStream stream(plan.limits.max_velocity, plan.limits.max_acceleration, w.col(0),
                                    {1e-3, 64, 16, 0.97});
  for (Eigen::Index k = 1; k < w.cols(); ++k) stream.push(w.col(k));
  stream.end();
  Eigen::VectorXd p(axes), vel(axes);
  int periods = 0;
  for (; periods < 100000 && !(stream.idle() && periods > 0); ++periods) {
    stream.next(p, vel);
    for (int i = 0; i < axes; ++i) {
      Drive& d = *drives[i];
      ASSERT_EQ(
          d.write(0x607A, 0, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(p[i]))), 4),
          0u);
      d.step(1 * ms);
      ASSERT_LE(std::abs(d.sim.demand_velocity()), plan.limits.max_velocity[i] + 1000.0) << "axis " << i;
      ASSERT_FALSE(d.sim.statusword() & statusword::following_error) << "axis " << i << " period " << periods;
    }
  }
  for (int i = 0; i < axes; ++i)
    EXPECT_EQ(drives[i]->sim.position_actual(), plan.target(plan.steps() - 1, i));
  EXPECT_LT(periods * 1e-3, plan.duration.sum() / 2) << "stop-and-go " << plan.duration.sum() << " s";
}

}  // namespace
