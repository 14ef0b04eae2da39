// The parts of serpentine-can around the controller: the can_frame records and error frames,
// the fd backend over a real socketpair (ENOBUFS-like back-pressure, the peer closing), the
// SocketCAN backend's refusal where there is no AF_CAN, the SQLite history (WAL, FULL, rows in
// and out), the retract plan, the exit codes, and the loop itself, which allocates nothing
// (every operator new of the process is counted, the history writer thread included).

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <thread>

#include "bus.hpp"
#include "cli.hpp"
#include "heap_counter.hpp"
#include "history.hpp"
#include "plan_fixture.hpp"
#include "runner.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "sha256.hpp"

using serpentine::test::heap_allocations;

using namespace serpentine;
using namespace serpentine::can;
using canopen::CanFrame;

namespace {

using test::make_plan;

std::string temp_path(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = std::string(dir ? dir : "/tmp") + "/serpentine_" + std::to_string(getpid()) + "_" + name;
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  return path;
}

std::vector<std::int64_t> targets_of(const Plan& plan, int step) {
  std::vector<std::int64_t> t(static_cast<std::size_t>(plan.manipulator.axes()));
  for (int a = 0; a < plan.manipulator.axes(); ++a) t[static_cast<std::size_t>(a)] = plan.target(step, a);
  return t;
}

}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

TEST(Records, FramesAndErrorFramesDecode) {
  const CanFrame frame = canopen::make_frame(0x601, {0x2F, 0x60, 0x60, 0x00, 0x01, 0, 0, 0});
  can_frame record;
  encode_record(frame, record);
  EXPECT_EQ(sizeof record, 16u);
  EXPECT_EQ(record.can_id, 0x601u);
  EXPECT_EQ(record.len, 8);
  BusInput input;
  ASSERT_TRUE(decode_record(record, input));
  EXPECT_FALSE(input.is_event);
  EXPECT_EQ(input.frame, frame);

  record = {};
  record.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  ASSERT_TRUE(decode_record(record, input));
  EXPECT_TRUE(input.is_event);
  EXPECT_EQ(input.event, BusEvent::bus_off);
  record.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  record.len = 8;
  record.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  EXPECT_EQ(error_frame_event(record), BusEvent::error_passive);
  record.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  EXPECT_EQ(error_frame_event(record), BusEvent::controller_overflow);
  record.data[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_EQ(error_frame_event(record), BusEvent::error_warning);
  record.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  EXPECT_EQ(error_frame_event(record), BusEvent::restarted);
  EXPECT_TRUE(canopen::bus_event_is_fatal(BusEvent::bus_off));
  EXPECT_FALSE(canopen::bus_event_is_fatal(BusEvent::restarted));

  record = {};
  record.can_id = CAN_EFF_FLAG | 0x12345;
  EXPECT_FALSE(decode_record(record, input));  // extended ids are not CANopen's
}

TEST(FdBus, CarriesRecordsPushesBackWhenThePeerStopsReadingAndReportsTheClose) {
  int pair[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, pair), 0);
  std::string error;
  std::unique_ptr<FdBus> bus = FdBus::from_fd(pair[0], error);
  ASSERT_TRUE(bus) << error;
  const CanFrame sync{0x080, 0, {}};
  int sent = 0;
  while (bus->send(sync, 0) == SendResult::sent && sent < 1000) ++sent;
  EXPECT_GE(sent, 8);  // about a CAN TX queue (txqueuelen 10), not the 200 kB of a default socket
  EXPECT_LE(sent, 16);
  EXPECT_EQ(bus->send(sync, 0), SendResult::would_block);
  EXPECT_FALSE(bus->wait_writable(monotonic_ns() + 1'000'000));
  can_frame record;
  for (int i = 0; i < sent; ++i) {
    ASSERT_EQ(recv(pair[1], &record, sizeof record, 0), 16);
    EXPECT_EQ(record.can_id, 0x080u);
  }
  EXPECT_TRUE(bus->wait_writable(monotonic_ns() + 100'000'000));
  EXPECT_EQ(bus->send(sync, 0), SendResult::sent);
  ASSERT_EQ(recv(pair[1], &record, sizeof record, 0), 16);

  encode_record(canopen::make_frame(0x181, {0x37, 0x06, 1, 0, 0, 0}), record);
  ASSERT_EQ(send(pair[1], &record, sizeof record, 0), 16);
  can_frame error_frame{};
  error_frame.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  ASSERT_EQ(send(pair[1], &error_frame, sizeof error_frame, 0), 16);
  std::array<BusInput, 8> in{};
  ASSERT_EQ(bus->receive(in.data(), in.size(), 0), 2u);
  EXPECT_EQ(in[0].frame.id, 0x181u);
  EXPECT_TRUE(in[1].is_event);
  EXPECT_EQ(in[1].event, BusEvent::bus_off);
  close(pair[1]);
  ASSERT_EQ(bus->receive(in.data(), in.size(), 0), 1u);
  EXPECT_EQ(in[0].event, BusEvent::closed);
  EXPECT_EQ(bus->receive(in.data(), in.size(), 0), 0u);  // reported once
  close(pair[0]);
}

TEST(FdBus, SocketCanStyleWaitRetriesToTheDeadlineInsteadOfTrustingPollout) {
  // A SocketCAN socket's POLLOUT would report room while the interface queue stays full: that
  // bus sleeps one retry interval and lets the caller try again until the deadline.
  int pair[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, pair), 0);
  std::string error;
  std::unique_ptr<FdBus> bus = FdBus::from_fd(pair[0], error, FdBus::TxWait::retry);
  ASSERT_TRUE(bus) << error;
  const CanFrame sync{0x080, 0, {}};
  while (bus->send(sync, 0) == SendResult::sent) {
  }
  const std::int64_t deadline = monotonic_ns() + 1'000'000'000;
  EXPECT_TRUE(bus->wait_writable(deadline));  // still full, but time is left: retry
  EXPECT_EQ(bus->send(sync, 0), SendResult::would_block);
  EXPECT_FALSE(bus->wait_writable(monotonic_ns() - 1));       // the deadline has passed: give up
  EXPECT_FALSE(bus->wait_writable(monotonic_ns() + 50'000));  // the last interval ends at the deadline
  bus.reset();
  close(pair[0]);
  close(pair[1]);
}
TEST(FdBus, RefusesWhatIsNotASeqpacketSocket) {
  std::string error;
  bool unavailable = false;
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  EXPECT_FALSE(FdBus::from_fd(pipe_fds[0], error));
  EXPECT_NE(error.find("not a socket"), std::string::npos) << error;
  int stream[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, stream), 0);
  EXPECT_FALSE(FdBus::from_fd(stream[0], error));
  EXPECT_NE(error.find("SOCK_SEQPACKET"), std::string::npos) << error;
  EXPECT_FALSE(open_bus("fd:999999", error, unavailable));
  EXPECT_TRUE(unavailable);
  EXPECT_FALSE(open_bus("fd:x", error, unavailable));
  EXPECT_FALSE(unavailable);
  EXPECT_FALSE(open_bus("vcan0", error, unavailable));
  EXPECT_NE(error.find("socketcan:IFACE"), std::string::npos) << error;
  for (int fd : {pipe_fds[0], pipe_fds[1], stream[0], stream[1]}) close(fd);
}

TEST(SocketCan, FailsWithAClearMessageWithoutTheInterface) {
  std::string error;
  bool unavailable = false;
  EXPECT_FALSE(open_bus("socketcan:can0", error, unavailable));
  EXPECT_TRUE(unavailable);
  // Here there is no AF_CAN at all; on a machine with SocketCAN but no can0 the message says so.
  EXPECT_TRUE(error.find("SocketCAN is not available") != std::string::npos ||
              error.find("no such interface") != std::string::npos)
      << error;
}

TEST(History, WalFullRowsInAndOutAndAForeignFileRefused) {
  const Plan plan = make_plan(4);
  const std::string path = temp_path("history.sqlite");
  std::string error;
  {
    std::unique_ptr<History> h = History::open(path, error);
    ASSERT_TRUE(h) << error;
    EXPECT_EQ(h->pragma("journal_mode"), "wal");
    EXPECT_EQ(h->pragma("synchronous"), "2");  // FULL
    ASSERT_TRUE(h->begin_run(plan, "plan.txt", "text of the plan", false, false, error)) << error;
    for (int s = 0; s < 3; ++s) ASSERT_TRUE(h->insert_step(plan, s, 1.7e9 + s, 0.1 * s)) << h->last_error();
    EXPECT_TRUE(h->insert_step(plan, 2, 1.7e9 + 2, 0.2));  // again: replaced, not doubled
    EXPECT_TRUE(h->log_event("fault", 2, "EMCY: words"));
  }
  {
    std::unique_ptr<History> h = History::open(path, error);
    ASSERT_TRUE(h) << error;
    EXPECT_EQ(h->meta("schema"), "serpentine-history");
    EXPECT_EQ(h->meta("plan_text"), "text of the plan");
    EXPECT_EQ(h->meta("plan_sha256"),
              "7f106c3773306d4659870778b24c5eae6def91ebdc4dde4e502a92fafa0cc0bb");  // hashlib's
    std::vector<HistoryEvent> events;
    ASSERT_TRUE(h->events(events, error)) << error;
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].kind, "fault");
    EXPECT_EQ(events[0].step, 2);
    EXPECT_EQ(events[0].detail, "EMCY: words");
    EXPECT_EQ(h->meta("axes"), "19");
    std::vector<HistoryRow> rows;
    ASSERT_TRUE(h->rows(rows, error)) << error;
    ASSERT_EQ(rows.size(), 3u);
    for (int s = 0; s < 3; ++s) {
      EXPECT_EQ(rows[s].step, s);
      EXPECT_DOUBLE_EQ(rows[s].base_mm, plan.base[s]);
      EXPECT_EQ(rows[s].targets, targets_of(plan, s));
    }
    ASSERT_TRUE(h->delete_step(2));
    std::vector<int> steps;
    ASSERT_TRUE(h->steps(steps, error));
    EXPECT_EQ(steps, (std::vector<int>{0, 1}));
  }
  {  // A new run of the same plan keeps the start until it reaches it again.
    std::unique_ptr<History> h = History::open(path, error);
    ASSERT_TRUE(h);
    ASSERT_TRUE(h->begin_run(plan, "plan.txt", "text of the plan", true, false, error));
    std::vector<int> steps;
    ASSERT_TRUE(h->steps(steps, error));
    EXPECT_EQ(steps, (std::vector<int>{0}));
    ASSERT_TRUE(h->insert_step(plan, 1, 0, 0));
  }
  // Joints and axes went with the step.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(
      sqlite3_prepare_v2(db, "SELECT (SELECT count(*) FROM step_axes), (SELECT count(*) FROM step_joints)",
                         -1, &s, nullptr),
      SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), 2 * 19);
  EXPECT_EQ(sqlite3_column_int(s, 1), 2 * 6);
  sqlite3_finalize(s);
  sqlite3_exec(db, "INSERT OR REPLACE INTO meta VALUES ('schema', 'something else')", nullptr, nullptr,
               nullptr);
  sqlite3_close(db);
  EXPECT_FALSE(History::open(path, error));
  EXPECT_NE(error.find("not a serpentine history"), std::string::npos) << error;
}

TEST(History, OneProcessAtATimeAndDryRunsMarked) {
  const Plan plan = make_plan(3);
  const std::string path = temp_path("locked.sqlite");
  std::string error;
  {
    std::unique_ptr<History> first = History::open(path, error);
    ASSERT_TRUE(first) << error;
    EXPECT_FALSE(History::open(path, error));  // another open file description: refused at once
    EXPECT_NE(error.find("is in use by another process"), std::string::npos) << error;
    ASSERT_TRUE(first->begin_run(plan, "p", "t", false, true, error)) << error;
    EXPECT_TRUE(first->dry_run());
    EXPECT_EQ(first->meta("dry_run"), "1");
    ASSERT_TRUE(first->insert_step(plan, 0, 0, 0)) << first->last_error();  // SQLite's locks still hold
  }
  std::unique_ptr<History> again = History::open(path, error);  // released with the first
  ASSERT_TRUE(again) << error;
  ASSERT_TRUE(again->begin_run(plan, "p", "t", false, false, error)) << error;
  EXPECT_FALSE(again->dry_run());
  EXPECT_EQ(again->meta("dry_run"), "0");
}

TEST(History, RetractDoesNotCreateAMissingHistory) {
  const std::string path = temp_path("missing.sqlite");
  std::string error;
  EXPECT_FALSE(History::open(path, error, /*create=*/false));
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
  EXPECT_NE(access(path.c_str(), F_OK), 0) << "the history was created";
}

TEST(History, ADamagedFileIsRefusedWhenOpenedBeforeAnythingMoves) {
  const Plan plan = make_plan(40);
  const std::string path = temp_path("damaged.sqlite");
  std::string error;
  {
    std::unique_ptr<History> h = History::open(path, error);
    ASSERT_TRUE(h) << error;
    ASSERT_TRUE(h->begin_run(plan, "p", "t", false, false, error)) << error;
    for (int s = 0; s < plan.steps(); ++s) ASSERT_TRUE(h->insert_step(plan, s, 0, 0)) << h->last_error();
  }  // closed: the WAL is checkpointed into the file
  std::FILE* f = std::fopen(path.c_str(), "r+b");
  ASSERT_TRUE(f);
  std::fseek(f, 0, SEEK_END);
  const long pages = std::ftell(f) / 4096;
  ASSERT_GE(pages, 4);
  std::fseek(f, 4096 * (pages / 2), SEEK_SET);  // a page in the middle: step rows
  const std::string garbage(4096, '\x5a');
  ASSERT_EQ(std::fwrite(garbage.data(), 1, garbage.size(), f), garbage.size());
  std::fclose(f);
  EXPECT_FALSE(History::open(path, error, false));
  EXPECT_NE(error.find("is damaged (SQLite quick_check: "), std::string::npos) << error;
  EXPECT_LT(error.size(), 400u) << error;
}

TEST(Retract, LegsGoBackRowByRowAndDeleteWhatTheyLeave) {
  const Plan plan = make_plan(5);
  std::vector<HistoryRow> rows;
  for (int s = 0; s <= 3; ++s) rows.push_back({s, plan.base[s], targets_of(plan, s), {}});
  Plan legs;
  std::vector<HistoryWriter::Action> actions;
  std::string error;
  ASSERT_TRUE(build_retract_plan(plan, rows, legs, actions, error)) << error;
  ASSERT_EQ(legs.steps(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(legs.target.row(i), plan.target.row(3 - i)) << "leg " << i;
    EXPECT_EQ(actions[i].at_step, 3 - i);
    EXPECT_EQ(actions[i].delete_step, i == 0 ? -1 : 4 - i);
    EXPECT_EQ(actions[i].insert_step, -1);
  }
  // Going back over a step takes as long as going forward over it.
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(legs.duration[i], plan.duration[4 - i], 1e-6);
  rows[2].targets[5] += 1;
  EXPECT_FALSE(build_retract_plan(plan, rows, legs, actions, error));
  EXPECT_NE(error.find("differs from the plan"), std::string::npos) << error;
  rows[2].targets[5] -= 1;
  rows.erase(rows.begin() + 2);  // a gap: 0, 1, 3
  EXPECT_FALSE(build_retract_plan(plan, rows, legs, actions, error));
  EXPECT_NE(error.find("step 2 is missing from the history"), std::string::npos) << error;
  rows.erase(rows.begin());  // 1, 3
  EXPECT_FALSE(build_retract_plan(plan, rows, legs, actions, error));
  EXPECT_NE(error.find("step 0 is missing"), std::string::npos) << error;
}

namespace {
// A retract of rows 0..3 of a 6-step plan from the drives of `network`, in simulated time.
LoopReport retract_from(const Plan& plan, RetractEnvelope& envelope, canopen::DriveNetwork& network) {
  std::vector<HistoryRow> rows;
  for (int s = 0; s <= 3; ++s) rows.push_back({s, plan.base[s], targets_of(plan, s), {}});
  Plan legs;
  std::vector<HistoryWriter::Action> actions;
  std::string error;
  EXPECT_TRUE(build_retract_plan(plan, rows, legs, actions, error)) << error;
  SimulatedBus bus(network);
  ImmediateRecorder recorder;
  LoopObserver observer(recorder, legs.steps());
  canopen::ControllerConfig config;
  config.approach_start = true;
  canopen::Controller controller(canopen::set_point_table(legs), config, &observer);
  observer.attach(controller);
  LoopOptions options;
  options.virtual_time = true;
  options.start_check = &envelope;
  Loop loop(controller, bus, recorder, options);
  return loop.run();
}
}  // namespace

TEST(Retract, MovesOnlyFromTheSegmentWhereTheHistoryStopped) {
  const Plan plan = make_plan(6);
  const std::int64_t window = 10;
  {  // Between step 3 (the last row) and step 4: where a run stopped mid-step.
    std::vector<std::int64_t> between = targets_of(plan, 3);
    for (int a = 0; a < plan.manipulator.axes(); ++a)
      between[static_cast<std::size_t>(a)] = (plan.target(3, a) + plan.target(4, a)) / 2;
    RetractEnvelope envelope(plan, 3, window);
    canopen::DriveNetwork network(simulated_drives(plan, between));
    const LoopReport report = retract_from(plan, envelope, network);
    EXPECT_FALSE(report.start_refused) << envelope.refusal();
    EXPECT_EQ(report.status, canopen::ControllerStatus::completed);
    for (int a = 0; a < plan.manipulator.axes(); ++a)
      EXPECT_EQ(network[a].position_actual(), plan.target(0, a));
  }
  {  // At step 3 exactly.
    RetractEnvelope envelope(plan, 3, window);
    canopen::DriveNetwork network(simulated_drives(plan, targets_of(plan, 3)));
    const LoopReport report = retract_from(plan, envelope, network);
    EXPECT_FALSE(report.start_refused) << envelope.refusal();
    EXPECT_EQ(report.status, canopen::ControllerStatus::completed);
  }
  {  // At step 0 although the history ends at 3: refused before anything moved.
    RetractEnvelope envelope(plan, 3, window);
    canopen::DriveNetwork network(simulated_drives(plan, targets_of(plan, 0)));
    const LoopReport report = retract_from(plan, envelope, network);
    EXPECT_TRUE(report.start_refused);
    EXPECT_EQ(report.status, canopen::ControllerStatus::stopped);
    const std::string why = envelope.refusal();
    EXPECT_NE(why.find("axis "), std::string::npos) << why;
    EXPECT_NE(why.find("outside the allowed window"), std::string::npos) << why;
    for (int a = 0; a < plan.manipulator.axes(); ++a)
      EXPECT_EQ(network[a].position_actual(), plan.target(0, a));
  }
  {  // One axis a little beyond the window of its segment: named, with its position and window.
    std::vector<std::int64_t> at = targets_of(plan, 3);
    int axis = 0;
    for (int a = 0; a < plan.manipulator.axes(); ++a)
      if (plan.target(2, a) == plan.target(3, a) && plan.target(3, a) == plan.target(4, a)) axis = a;
    RetractEnvelope envelope(plan, 3, window);
    at[static_cast<std::size_t>(axis)] = envelope.high(axis) + 1;
    canopen::DriveNetwork network(simulated_drives(plan, at));
    const LoopReport report = retract_from(plan, envelope, network);
    EXPECT_TRUE(report.start_refused);
    const std::string why = envelope.refusal();
    EXPECT_NE(why.find("axis " + std::to_string(axis) + " (node"), std::string::npos) << why;
    EXPECT_NE(why.find("is at " + std::to_string(envelope.high(axis) + 1) + " counts"), std::string::npos)
        << why;
    EXPECT_NE(why.find(std::to_string(envelope.low(axis)) + ".." + std::to_string(envelope.high(axis))),
              std::string::npos)
        << why;
  }
}

TEST(ExitCodes, OnePerFaultClass) {
  canopen::Fault f;
  EXPECT_EQ(fault_exit_code(f, 0), 0);
  std::vector<int> seen;
  for (int k = 1; k < static_cast<int>(canopen::FaultClass::operator_stop); ++k) {
    f.kind = static_cast<canopen::FaultClass>(k);
    seen.push_back(fault_exit_code(f, 0));
  }
  EXPECT_EQ(seen.front(), 10);  // heartbeat missing
  EXPECT_EQ(seen.back(), 24);   // history failure
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_EQ(seen[i], seen[i - 1] + 1);
  f.kind = canopen::FaultClass::operator_stop;
  EXPECT_EQ(fault_exit_code(f, SIGINT), 130);
  EXPECT_EQ(fault_exit_code(f, SIGTERM), 143);
  EXPECT_EQ(fault_exit_code(f, SIGHUP), 129);
}

TEST(HistoryWriter, StepsThatCompleteTogetherEachGetTheirRow) {
  // A continuous stream does not wait for the rows: while the disk is busy several steps can
  // complete, and the writer sees only the newest. Every one of them must still be written.
  const Plan plan = make_plan(5);
  std::string error;
  std::unique_ptr<History> history = History::open(temp_path("together.sqlite"), error);
  ASSERT_TRUE(history) << error;
  ASSERT_TRUE(history->begin_run(plan, "p", "t", false, false, error));
  std::vector<HistoryWriter::Action> actions;
  for (int s = 0; s < plan.steps(); ++s) actions.push_back({s, -1, s});
  HistoryWriter writer(*history, plan, actions, 0);
  writer.start();
  writer.submit(3, 3'000'000);  // steps 0..3 completed before the writer woke
  writer.wait_for(3);
  writer.submit(4, 4'000'000);
  writer.finish();
  EXPECT_FALSE(writer.failed());
  EXPECT_EQ(writer.recorded(), 4);
  std::vector<int> steps;
  ASSERT_TRUE(history->steps(steps, error)) << error;
  EXPECT_EQ(steps, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(Loop, ADryRunCompletesLogsCandumpAndAllocatesNothing) {
  const Plan plan = make_plan(5);
  const std::string log_path = temp_path("dry.log"), history_path = temp_path("dry.sqlite");
  canopen::DriveNetwork network(simulated_drives(plan, targets_of(plan, 0)));
  SimulatedBus bus(network);
  FrameLog log;
  std::string error;
  ASSERT_TRUE(log.open(log_path, error)) << error;
  std::unique_ptr<History> history = History::open(history_path, error);
  ASSERT_TRUE(history) << error;
  ASSERT_TRUE(history->begin_run(plan, "p", "t", false, false, error));
  std::vector<HistoryWriter::Action> actions;
  for (int s = 0; s < plan.steps(); ++s) actions.push_back({s, -1, s});
  HistoryWriter writer(*history, plan, actions, 0);
  LoopObserver observer(writer, plan.steps());
  canopen::ControllerConfig config;
  config.hold_after_step = true;
  canopen::Controller controller(canopen::set_point_table(plan), config, &observer);
  observer.attach(controller);
  LoopOptions options;
  options.virtual_time = true;
  options.log = &log;
  writer.start();
  Loop loop(controller, bus, writer, options);

  const std::uint64_t before = heap_allocations.load();
  const LoopReport report = loop.run();
  const std::uint64_t during = heap_allocations.load() - before;
  writer.finish();

  EXPECT_EQ(report.status, canopen::ControllerStatus::completed);
  EXPECT_EQ(during, 0u);
  EXPECT_EQ(writer.recorded(), 4);
  std::vector<int> steps;
  ASSERT_TRUE(history->steps(steps, error));
  EXPECT_EQ(steps, (std::vector<int>{0, 1, 2, 3, 4}));
  for (int a = 0; a < plan.manipulator.axes(); ++a)
    EXPECT_EQ(network[a].position_actual(), plan.target(4, a));
  ASSERT_TRUE(log.close(error));
  std::ifstream in(log_path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  EXPECT_EQ(lines.size(), controller.stats().frames_sent);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[0], "(0.000000) can0 000#8000");  // NMT enter pre-operational, all nodes
  EXPECT_EQ(lines[1], "(0.000000) can0 77F#05");    // our heartbeat
  for (const std::string& l : lines) EXPECT_TRUE(canopen::parse_candump(l)) << l;
  EXPECT_EQ(lines[2], "(0.011000) can0 601#4000100000000000");  // upload 0x1000 after the 10 ms settle
  EXPECT_NE(std::find_if(lines.begin(), lines.end(),
                         [](const std::string& l) {
                           return l.find(" can0 601#2F60600001000000") != std::string::npos;
                         }),
            lines.end());  // 0x6060 = 1
}

TEST(Loop, TheRealTimeLoopOverAnFdAllocatesNothing) {
  // The executable's loop in real time (clock_nanosleep to absolute deadlines) on the fd
  // backend, with the drives served by a thread on the other end of the socketpair.
  const Plan plan = make_plan(3);
  int pair[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, pair), 0);
  std::string error;
  std::unique_ptr<FdBus> bus = FdBus::from_fd(pair[0], error);
  ASSERT_TRUE(bus) << error;
  canopen::DriveNetwork network(simulated_drives(plan, targets_of(plan, 0)));
  std::atomic<bool> done{false};
  std::thread drives([&] {
    std::array<CanFrame, 256> out{};
    while (!done.load()) {
      const std::int64_t now = monotonic_ns();
      can_frame record;
      while (recv(pair[1], &record, sizeof record, MSG_DONTWAIT) == sizeof record) {
        BusInput input;
        if (decode_record(record, input) && !input.is_event) network.send(input.frame, now);
      }
      network.tick(now);
      const std::size_t n = network.collect(now, out);
      for (std::size_t i = 0; i < n; ++i) {
        encode_record(out[i], record);
        send(pair[1], &record, sizeof record, MSG_NOSIGNAL);
      }
      timespec pause{0, 200'000};
      nanosleep(&pause, nullptr);
    }
  });
  ImmediateRecorder recorder;
  LoopObserver observer(recorder, plan.steps());
  canopen::ControllerConfig config;
  config.hold_after_step = true;
  config.sdo_timeout_ns = 300'000'000;  // shared machines stall processes for tens of ms
  config.pdo_timeout_ns = 300'000'000;
  config.step_margin_ns = 300'000'000;
  config.tx_deadline_ns = 200'000'000;
  canopen::Controller controller(canopen::set_point_table(plan), config, &observer);
  observer.attach(controller);
  Loop loop(controller, *bus, recorder, LoopOptions{});

  const std::uint64_t before = heap_allocations.load();
  const LoopReport report = loop.run();
  const std::uint64_t during = heap_allocations.load() - before;
  done = true;
  drives.join();
  close(pair[0]);
  close(pair[1]);

  char text[512];
  canopen::describe_fault(controller.fault(), text, sizeof text);
  EXPECT_EQ(report.status, canopen::ControllerStatus::completed) << text;
  EXPECT_EQ(during, 0u);
  // Enough cycles for the zero above to mean something: every step takes several (set-point,
  // acknowledge, target reached); a count of wall-clock cycles would fail on a loaded machine.
  EXPECT_GT(report.cycles, 10u * plan.steps());
  std::printf(
      "real-time loop: %llu cycles, %llu overruns, work max %.0f us mean %.1f us, latency max %.0f us "
      "mean %.1f us, ENOBUFS %llu\n",
      static_cast<unsigned long long>(report.cycles), static_cast<unsigned long long>(report.overruns),
      report.max_work_ns * 1e-3, report.total_work_ns * 1e-3 / report.cycles, report.max_latency_ns * 1e-3,
      report.total_latency_ns * 1e-3 / report.cycles,
      static_cast<unsigned long long>(controller.stats().tx_blocked));
}
