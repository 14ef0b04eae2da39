// serpentine-can-sim: the drives of a plan (DriveNetwork of CiA 402 simulators) on the far end
// of a SEQPACKET socket carrying 16-byte struct can_frame records, for tests and demos of
// serpentine-can without CAN hardware. With --listen it serves one host session after another
// on a unix socket path, the drives keeping their state in between (a host killed with -9, then
// `retract`). It can inject one fault at a chosen step of the plan, recognising the steps from
// the set-points the host sends, and writes what the drives ended up doing as JSON.

#include <linux/can.h>
#include <linux/can/error.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bus.hpp"
#include "cli.hpp"
#include "runner.hpp"
#include "serpentine/canopen/drive_network.hpp"

using namespace serpentine;
using namespace serpentine::canopen;
using serpentine::can::say;
using serpentine::can::whole_number;

namespace {

constexpr const char* description =
    R"(Simulated CiA 402 drives for the nodes of PLAN, at the targets of step S (default 0), answering
a serpentine-can host on fd N (one session) or on a SOCK_SEQPACKET unix socket at PATH (sessions
one after another; the drives keep their state). After the last session the drives run on for
--linger-ms (default 500), then the JSON report is written and the program exits; SIGTERM does
the same at once.)";

constexpr const char* fault_kinds =
    R"(Fault KIND, injected when step K's first set-point arrives plus D ms (default 100), on node ID
(default: the axis that moves most in step K):
  heartbeat        the drive's heartbeat stops
  emcy             the drive sends EMCY 0x4210 (device temperature) and keeps going
  fault            the drive faults, its EMCY lost: only the statusword tells
  following-error  the actual position lags 20000 counts (statusword bit 13, EMCY 0x8611)
  reboot           the drive power-cycles (boot-up, pre-operational)
  bus-off          an error frame CAN_ERR_BUSOFF reaches the host
  tx-full          the host's frames are not read for --stall-ms (default 400): its TX queue fills
  overrun          the drive runs step K at a quarter of its profile velocity
  sdo-abort        the first SDO request of step K is answered with abort 0x06090031
  sdo-timeout      the first SDO request of step K is lost)";

volatile std::sig_atomic_t stopping = 0;
extern "C" void on_signal(int) { stopping = 1; }

std::int64_t now_ns() { return can::monotonic_ns(); }

enum class Kind {
  none,
  heartbeat,
  emcy,
  fault,
  following_error,
  reboot,
  bus_off,
  tx_full,
  overrun,
  sdo_abort,
  sdo_timeout
};

struct KindName {
  Kind kind;
  const char* name;
};
constexpr KindName kind_names[] = {
    {Kind::heartbeat, "heartbeat"}, {Kind::emcy, "emcy"},
    {Kind::fault, "fault"},         {Kind::following_error, "following-error"},
    {Kind::reboot, "reboot"},       {Kind::bus_off, "bus-off"},
    {Kind::tx_full, "tx-full"},     {Kind::overrun, "overrun"},
    {Kind::sdo_abort, "sdo-abort"}, {Kind::sdo_timeout, "sdo-timeout"},
};

const char* kind_name(Kind k) {
  for (const KindName& n : kind_names)
    if (n.kind == k) return n.name;
  return "none";
}

struct Options {
  std::string plan, listen, report;
  int fd = -1, start_step = 0, at_step = 1, node = 0, sessions = 1;
  long delay_ms = 100, stall_ms = 400, linger_ms = 500;
  Kind kind = Kind::none;
};

class Simulator {
 public:
  Simulator(const Plan& plan, const Options& o, const std::vector<std::int64_t>& start)
      : plan_(plan), o_(o), net_(can::simulated_drives(plan, start)) {
    const int axes = plan.manipulator.axes();
    last_controlword_.assign(128, 0);
    set_points_.resize(static_cast<std::size_t>(axes));
    arrivals_.resize(static_cast<std::size_t>(axes));
    if (o.kind != Kind::none) {
      node_ = o.node;
      if (node_ == 0) {
        int best = 0;
        std::int64_t most = -1;
        const int k = std::max(1, std::min(o.at_step, plan.steps() - 1));
        for (int a = 0; a < axes && k < plan.steps(); ++a) {
          const std::int64_t d = std::llabs(plan.target(k, a) - plan.target(k - 1, a));
          if (d > most) most = d, best = a;
        }
        node_ = plan.manipulator.node_id[best];
      }
      if (!net_.find(static_cast<std::uint8_t>(node_)))
        throw std::invalid_argument("--node: not a node of the plan");
      const bool sdo = o.kind == Kind::sdo_abort || o.kind == Kind::sdo_timeout;
      if (sdo && o.at_step == 0) sdo_armed_ = true;
    }
  }

  int run() {
    int listener = -1;
    if (!o_.listen.empty()) {
      listener = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
      sockaddr_un address{};
      address.sun_family = AF_UNIX;
      if (o_.listen.size() >= sizeof address.sun_path) {
        say("--listen %s: path too long", o_.listen.c_str());
        return 2;
      }
      std::strcpy(address.sun_path, o_.listen.c_str());
      unlink(o_.listen.c_str());
      if (listener < 0 || bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address) < 0 ||
          listen(listener, 4) < 0) {
        say("--listen %s: %s", o_.listen.c_str(), std::strerror(errno));
        return 1;
      }
    } else {
      session_ = o_.fd;
      begin_session();
    }
    std::int64_t linger_until = -1;
    std::int64_t next_tick = now_ns();
    while (!stopping) {
      std::int64_t now = now_ns();
      pollfd fds[2];
      int count = 0;
      if (session_ >= 0 && now >= stall_until_) fds[count++] = {session_, POLLIN, 0};
      if (session_ < 0 && listener >= 0 && linger_until < 0) fds[count++] = {listener, POLLIN, 0};
      const std::int64_t wait = std::max<std::int64_t>(0, next_tick - now);
      timespec timeout{0, static_cast<long>(wait)};
      ppoll(fds, static_cast<nfds_t>(count), &timeout, nullptr);
      now = now_ns();
      if (session_ < 0 && listener >= 0 && linger_until < 0) {
        const int fd = accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
        if (fd >= 0) {
          session_ = fd;
          begin_session();
        }
      }
      if (session_ >= 0 && now >= stall_until_ && !read_host(now)) {
        close(session_);
        session_ = -1;
        ++ended_;
        if (listener < 0 || ended_ >= o_.sessions) linger_until = now + o_.linger_ms * 1'000'000;
      }
      if (inject_at_ >= 0 && now >= inject_at_) {
        inject(now);
        inject_at_ = -1;
      }
      net_.tick(now);
      forward_drive_frames(now);
      if (now >= next_tick) next_tick = now + 1'000'000;
      if (linger_until >= 0 && now >= linger_until) break;
    }
    if (listener >= 0) {
      close(listener);
      unlink(o_.listen.c_str());
    }
    return write_report() ? 0 : 1;
  }

 private:
  void begin_session() {
    ++sessions_;
    std::fill(last_controlword_.begin(), last_controlword_.end(), 0);
    step_started_ = -1;  // a new host starts its own count of steps
    int sndbuf = 1 << 20;
    setsockopt(session_, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  }

  // Every host frame waiting; false when the host has gone.
  bool read_host(std::int64_t now) {
    while (true) {
      can_frame record;
      const ssize_t got = recv(session_, &record, sizeof record, MSG_DONTWAIT);
      if (got < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      if (got == 0) return false;
      if (got != static_cast<ssize_t>(sizeof record)) continue;
      can::BusInput input;
      if (!can::decode_record(record, input) || input.is_event) continue;
      host_frame(input.frame, now);
      if (now < stall_until_) return true;  // tx-full began: leave the rest unread
    }
  }

  void host_frame(const CanFrame& frame, std::int64_t now) {
    const CobId id = classify(frame.id);
    bool forward = true;
    if (frame.id == cob::nmt && frame.dlc == 2 &&
        frame.data[0] == static_cast<std::uint8_t>(NmtCommand::start)) {
      if (injecting_sdo() && o_.at_step == 1 && sessions_ == 1) sdo_armed_ = true;
    } else if (id.function == CobFunction::rpdo1 && frame.dlc >= 6) {
      const std::uint16_t word = get_u16(&frame.data[0]);
      const std::uint16_t previous = last_controlword_[id.node];
      last_controlword_[id.node] = word;
      if ((word & controlword::new_set_point) && !(previous & controlword::new_set_point))
        new_set_point(id.node, get_i32(&frame.data[2]), now);
    } else if (id.function == CobFunction::sdo_rx && sdo_armed_) {
      sdo_armed_ = false;
      injected_ = true;
      injected_ns_ = now;
      if (o_.kind == Kind::sdo_abort) {
        net_.find(id.node)->abort_next_sdo(sdo_abort::value_too_high);
      } else {
        forward = false;  // lost on the bus: the host times out
      }
    }
    if (forward) net_.send(frame, now);
  }

  bool injecting_sdo() const { return o_.kind == Kind::sdo_abort || o_.kind == Kind::sdo_timeout; }

  void new_set_point(std::uint8_t node, std::int32_t target, std::int64_t now) {
    const int axis = axis_of(node);
    DriveSimulator* drive = net_.find(node);
    if (axis < 0 || !drive) return;
    set_points_[static_cast<std::size_t>(axis)].push_back(target);
    arrivals_[static_cast<std::size_t>(axis)].push_back(drive->position_actual());
    int step = -1;
    for (int k = std::max(0, step_started_); k < plan_.steps(); ++k)
      if (plan_.target(k, axis) == target) {
        step = k;
        break;
      }
    if (step > step_started_) {
      step_started_ = step;
      max_step_started_ = std::max(max_step_started_, step);
      started_step(step, now);
    }
    if (o_.kind == Kind::overrun && !injected_ && step == o_.at_step && node == node_ && sessions_ == 1) {
      // The move about to start runs at a quarter of the planned velocity.
      const auto slow = static_cast<std::uint32_t>(std::max<std::int64_t>(1, plan_.velocity(step, axis) / 4));
      drive->receive(sdo_download_request(node, object::profile_velocity, 0, slow, 4), now);
      swallow_sdo_answer_ = true;
      injected_ = true;
      injected_ns_ = now;
    }
  }

  void started_step(int step, std::int64_t now) {
    if (o_.kind == Kind::none || injected_ || sessions_ != 1) return;
    if (injecting_sdo()) {
      if (o_.at_step >= 2 && step == o_.at_step - 1) sdo_armed_ = true;
      return;
    }
    if (o_.kind != Kind::overrun && step == o_.at_step) inject_at_ = now + o_.delay_ms * 1'000'000;
  }

  void inject(std::int64_t now) {
    DriveSimulator& drive = *net_.find(static_cast<std::uint8_t>(node_));
    const auto node = static_cast<std::uint8_t>(node_);
    injected_ = true;
    injected_ns_ = now;
    switch (o_.kind) {
      case Kind::heartbeat:
        drive.stop_heartbeat();
        break;
      case Kind::emcy:
        send_host(emcy_frame(node, 0x4210, error_register::generic | error_register::temperature));
        break;
      case Kind::fault:
        drop_emcy_ = true;
        drive.raise_fault(now, emcy_code::continuous_over_current);
        break;
      case Kind::following_error:
        drive.raise_following_error(20'000);
        break;
      case Kind::reboot:
        drive.reboot(now);
        break;
      case Kind::bus_off: {
        can_frame record{};
        record.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
        record.len = CAN_ERR_DLC;
        send_record(record);
        break;
      }
      case Kind::tx_full:
        stall_until_ = now + o_.stall_ms * 1'000'000;
        break;
      default:
        break;
    }
  }

  void forward_drive_frames(std::int64_t now) {
    std::array<CanFrame, 256> out{};
    std::size_t n;
    while ((n = net_.collect(now, out)) > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        const CobId id = classify(out[i].id);
        if (drop_emcy_ && id.function == CobFunction::emcy && id.node == node_) continue;
        if (swallow_sdo_answer_ && id.function == CobFunction::sdo_tx && id.node == node_) {
          swallow_sdo_answer_ = false;
          continue;
        }
        send_host(out[i]);
      }
      if (n < out.size()) break;
    }
  }

  void send_host(const CanFrame& frame) {
    can_frame record;
    can::encode_record(frame, record);
    send_record(record);
  }

  void send_record(const can_frame& record) {
    if (session_ < 0) return;  // no host: the frame goes nowhere, as on an idle bus
    for (int attempt = 0; attempt < 50; ++attempt) {
      if (send(session_, &record, sizeof record, MSG_DONTWAIT | MSG_NOSIGNAL) == sizeof record) return;
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ENOBUFS) return;
      pollfd p{session_, POLLOUT, 0};
      poll(&p, 1, 1);
    }
    ++dropped_to_host_;
  }

  int axis_of(std::uint8_t node) const {
    for (int a = 0; a < plan_.manipulator.axes(); ++a)
      if (plan_.manipulator.node_id[a] == node) return a;
    return -1;
  }

  bool write_report() {
    std::ostringstream j;
    j << "{\n  \"sessions\": " << sessions_ << ",\n  \"max_step_started\": " << max_step_started_
      << ",\n  \"frames_dropped_to_host\": " << dropped_to_host_ << ",\n  \"fault\": {\"kind\": \""
      << kind_name(o_.kind) << "\", \"at_step\": " << o_.at_step << ", \"node\": " << node_
      << ", \"injected\": " << (injected_ ? "true" : "false") << "},\n  \"drives\": [\n";
    for (int a = 0; a < plan_.manipulator.axes(); ++a) {
      const DriveSimulator& d = *net_.find(static_cast<std::uint8_t>(plan_.manipulator.node_id[a]));
      const auto list = [&](const std::vector<std::int32_t>& v) {
        std::string s = "[";
        for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
        return s + "]";
      };
      j << "    {\"axis\": " << a << ", \"node\": " << int(d.node_id()) << ", \"nmt\": \""
        << nmt_state_name(d.nmt_state()) << "\", \"state\": \"" << drive_state_name(d.drive_state())
        << "\", \"statusword\": " << d.statusword() << ", \"controlword\": " << d.controlword()
        << ", \"position\": " << d.position_actual() << ", \"active_target\": " << d.active_target()
        << ", \"moving\": " << (d.moving() ? "true" : "false")
        << ", \"set_points\": " << list(set_points_[static_cast<std::size_t>(a)])
        << ", \"arrivals\": " << list(arrivals_[static_cast<std::size_t>(a)]) << "}"
        << (a + 1 < plan_.manipulator.axes() ? "," : "") << "\n";
    }
    j << "  ]\n}\n";
    if (o_.report.empty()) return true;
    std::ofstream out(o_.report);
    out << j.str();
    return static_cast<bool>(out);
  }

  const Plan& plan_;
  const Options& o_;
  DriveNetwork net_;
  int session_ = -1, sessions_ = 0, ended_ = 0;
  int node_ = 0;
  int step_started_ = -1, max_step_started_ = -1;
  bool sdo_armed_ = false, injected_ = false, drop_emcy_ = false, swallow_sdo_answer_ = false;
  std::int64_t inject_at_ = -1, injected_ns_ = 0, stall_until_ = 0;
  std::uint64_t dropped_to_host_ = 0;
  std::vector<std::uint16_t> last_controlword_;
  std::vector<std::vector<std::int32_t>> set_points_, arrivals_;
};

int usage(const std::string& message) {
  say("%s", message.c_str());
  std::fputs("run 'serpentine-can-sim --help' for usage\n", stderr);
  return 2;
}

// The options into `o`: -1 to go on, else the exit code (0 for --help, 2 for a usage error).
int parse(int argc, char** argv, Options& o) {
  CLI::App app(description, "serpentine-can-sim");
  app.footer(fault_kinds);
  app.add_option("--plan", o.plan, "the plan whose drives are simulated")->type_name("PLAN")->required();
  app.add_option("--fd", o.fd, "an open SOCK_SEQPACKET end to serve (one session)")
      ->type_name("N")
      ->check(whole_number(0, 1'000'000));
  app.add_option("--listen", o.listen, "a unix socket to serve sessions on, one after another")
      ->type_name("PATH")
      ->excludes("--fd");
  app.add_option("--start-step", o.start_step, "the drives start at step S's targets (default 0)")
      ->type_name("S")
      ->check(whole_number(0, 100'000'000));
  app.add_option("--report", o.report, "what the drives ended up doing")->type_name("FILE.json");
  const CLI::Validator fault_kind(
      [&o](std::string& name) {
        std::string known;
        for (const KindName& k : kind_names) {
          if (name == k.name) o.kind = k.kind;
          known += (known.empty() ? "" : ", ") + std::string(k.name);
        }
        return o.kind == Kind::none ? "unknown fault kind '" + name + "' (expected " + known + ")" : "";
      },
      "");
  app.add_option("--fault", "the fault to inject (below)")->type_name("KIND")->check(fault_kind);
  app.add_option("--at-step", o.at_step, "the step of the fault (default 1)")
      ->type_name("K")
      ->check(whole_number(0, 100'000'000));
  app.add_option("--delay-ms", o.delay_ms, "after the step's first set-point (default 100)")
      ->type_name("D")
      ->check(whole_number(0, 100'000));
  app.add_option("--node", o.node, "the faulty node")->type_name("ID")->check(whole_number(1, 127));
  app.add_option("--stall-ms", o.stall_ms, "tx-full: how long the host's frames go unread (default 400)")
      ->type_name("MS")
      ->check(whole_number(1, 100'000));
  app.add_option("--sessions", o.sessions, "host sessions to serve with --listen (default 1)")
      ->type_name("N")
      ->check(whole_number(1, 1000));
  app.add_option("--linger-ms", o.linger_ms,
                 "how long the drives run on after the last session (default 500)")
      ->type_name("MS")
      ->check(whole_number(0, 100'000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return usage(e.what());
  }
  if ((o.fd >= 0) == !o.listen.empty()) return usage("expected exactly one of --fd N and --listen PATH");
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  serpentine::can::set_program_name("serpentine-can-sim");
  Options o;
  if (const int code = parse(argc, argv, o); code >= 0) return code;
  std::ifstream in(o.plan, std::ios::binary);
  Plan plan;
  const PlanError e = in ? read_plan(in, plan) : PlanError{0, "file", "cannot open '" + o.plan + "'"};
  if (!e.ok()) {
    say("%s: %s", o.plan.c_str(), e.what().c_str());
    return 1;
  }
  if (o.start_step >= plan.steps()) return usage("--start-step: beyond the plan's steps");
  std::vector<std::int64_t> start(static_cast<std::size_t>(plan.manipulator.axes()));
  for (int a = 0; a < plan.manipulator.axes(); ++a)
    start[static_cast<std::size_t>(a)] = plan.target(o.start_step, a);
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
  try {
    Simulator simulator(plan, o, start);
    return simulator.run();
  } catch (const std::exception& ex) {
    say("%s", ex.what());
    return 1;
  }
}
