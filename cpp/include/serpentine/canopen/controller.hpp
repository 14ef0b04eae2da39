#pragma once
// The plan executor (docs/design.md §9, §15): a sans-IO CANopen master that brings up every drive of a
// plan and runs its steps in CiA 402 profile position mode (stop-and-go), or, with `motion =
// continuous`, streams them in cyclic synchronous position (a set-point every SYNC, through the
// steps without stopping; detail/controller_stream.hpp), the table's rows or waypoints pushed
// online (`online`: push_waypoint / end_waypoints / halt_motion / resume_motion / finish, for the
// teleop executor). Frames and time in (`receive`,
// `bus_event`, `tick`), frames out (`tx_front` / `tx_pop`), status codes out. No sockets, no
// clock, no exceptions and no allocation after construction: the same object runs in the
// serpentine-can executable, against the drive simulator in the tests, and over a recorded log.
//
// Sequence (every timeout is a ControllerConfig field):
//   1. NMT "enter pre-operational" to all nodes, then per drive by expedited SDO, all drives in
//      parallel (bring_up.hpp, object_dictionary.hpp, pdo_config.hpp): upload 0x1000 (must be a
//      CiA 402 device); without an EDS upload the required objects (a missing one refuses, named);
//      0x6502 (profile position must be supported), 0x1001 and 0x603F (reported); the RPDO and
//      TPDO of the drive's PdoLayout written in CiA 301 order and read back; its other TPDOs
//      disabled; 0x6060 = 1 with 0x6061 polled until it shows 1 (`mode_timeout_ns`); software
//      limits 0x607D:1/2 and max velocity 0x607F from the plan, profile velocity / acceleration /
//      deceleration 0x6081/0x6083/0x6084 (the drive limits), quick stop option 0x605A and
//      deceleration 0x6085; 0x1016:0 and its entries read, our consumer entry (our node,
//      `drive_consumer_ms`) written to a free sub-index; producer 0x1017. An optional object the
//      drive lacks (its EDS, or abort 0x06020000 / 0x06090011) is skipped and noted. From the
//      0x1017 confirmation on, that drive's heartbeat is watched (2.5 periods).
//   2. NMT start; SYNC every `sync_period_ns`; the TPDO (statusword, position) answers SYNCs.
//   3. CiA 402 FSA by RPDO1, one command at a time per drive, each checked in a TPDO1 that
//      answers a SYNC sent after the command: fault -> 0x00 -> 0x80, then 0x06 -> 0x07 -> 0x0F.
//      A drive found already in operation enabled (a previous session) first gets 0x07, so that
//      no halted or buffered move of that session resumes. One fault reset per drive per
//      bring-up: a fault that 0x80 does not clear, or a fault after that reset, is a bring-up
//      fault; the whole bring-up (start() to every drive enabled) has `bring_up_timeout_ns`.
//   4. Step 0 (the start): every axis must be within `start_window` counts of the step-0
//      targets (or, with `approach_start`, is moved there with profiles `synchronize` computes
//      from the actual positions at `approach_speed_fraction` of the drive limits); every axis
//      then gets its step-0 target as a set-point, so that "target reached" means the start.
//   5. Step k: SDO 0x6081/0x6083/0x6084 of every axis that moves (values the drive already has
//      are not written again), then in one cycle RPDO1 target + new set-point (bit 4) to every
//      moving axis; on set-point acknowledge (bit 12) bit 4 is cleared; the axis is done when a
//      later TPDO1 shows bit 12 clear, target reached (bit 10) and the position within
//      `target_window` of the target. Axes that do not move must show the same. All done within
//      duration + end tolerance + margin, or the step overruns.
//   6. "Step k completed" goes to the observer only then; with `hold_after_step` the next step
//      waits for `step_recorded(k)` (the history row is durable).
//   Continuous (`motion = continuous`): in step 1 every drive is asked first (0x1000, 0x6502, ...);
//      if every 0x6502 has bit 7 the run is CSP: 0x6060 = 8 (0x6061 polled until 8), 0x60C2:1/2 =
//      the SYNC period in ms / -3, 0x6065 = following_error_window, no 0x6081/0x6083 (0x6084 once,
//      the halt ramp); else the whole run is profile position, a DriveNote (no_csp) per drive
//      without it (online mode: a bring-up fault). Steps 4-6 become the stream: step 0 from where
//      the axes are to the start, then every SYNC one RPDO1 per axis (0x0F, 0x607A = the stream's
//      set-point); a step completes when the stream has passed its waypoint and every axis has
//      answered a later SYNC (where the stream rests on it: within target_window, by end tolerance
//      + margin); `hold_after_step` gates the rows by recorded step + `lookahead`. Each TPDO is
//      checked against the set-point sent the SYNC before (`following_error_window`).
//   7. After the last step: the drives' heartbeat consumer entries are switched off (0x1016:n = 0) and
//      NMT "enter pre-operational" stops the PDOs; the drives stay enabled at the last targets.
//      The NMT command waits until every drive has sent a heartbeat after the last step was
//      confirmed (the watch runs on), so that a producer lost during the last step is reported.
//
// Faults: the first one wins (later ones are counted); the TX queue is flushed of everything
// not yet sent (no set-point leaves after a fault) and the reaction goes to every axis by
// RPDO1: quick stop (0x02) for a fault, halt (0x10F) for an operator stop or a history failure
// (continuous: the halt brakes along the path through the stream, within the limits, and a fault
// during that braking turns it into the quick stop).
// A drive whose heartbeat says it is not operational ignores RPDO1: it gets the same controlword
// by SDO download to 0x6040 (after an NMT "enter pre-operational" to it if it is stopped), and
// its standstill is read by SDO (0x6041, 0x6064). The controller then waits until every axis
// reports standstill in what it observed after the reaction: its state says so (out of operation
// enabled / quick stop active, or halted with bit 10, or quick stop active for two intervals) AND
// its velocity, the change of 0x6064 between two TPDOs or two SDO reads over the time between
// them, is at most `standstill_velocity` (a disabled drive may still coast, an arm sag), or it
// rebooted (a boot-up: power stage off), or `stop_timeout_ns` passes. A drive that sent an
// EMCY is asked for 0x1001 and 0x603F meanwhile, and the answers go to the observer as notes. Before NMT
// start nothing can move, so the reaction is none. If the bus cannot carry the reaction (TX full, bus-off)
// the drives' own heartbeat consumers (0x1016, `drive_consumer_ms`) stop them when our heartbeat stops.
//
// The fault classes and what detects them: controller_fault.hpp. The parts of the executor are
// defined in detail/controller_{io,sdo_jobs,bring_up,steps,stream,fault_reaction}.hpp, included at the end.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/controller_config.hpp"
#include "serpentine/canopen/controller_fault.hpp"
#include "serpentine/canopen/controller_phase.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"
#include "serpentine/canopen/set_point_table.hpp"
#include "serpentine/motion.hpp"

namespace serpentine::canopen {

class Controller {
 public:
  /// Setup: throws std::invalid_argument for a configuration or set-point table it cannot run.
  /// `observer` must outlive the controller; the table is kept (a Plan converts to one with
  /// `set_point_table` in plan_set_points.hpp).
  Controller(SetPointTable set_points, const ControllerConfig& config, ControllerObserver* observer = nullptr)
      : table_(std::move(set_points)), config_(config), observer_(observer) {
    const std::string error = config.validation_error();
    if (!error.empty()) throw std::invalid_argument("controller config: " + error);
    axes_count_ = table_.axes();
    if (table_.steps() < 1) throw std::invalid_argument("plan: expected at least one step");
    if (table_.target.rows() != table_.steps() || table_.target.cols() != axes_count_ ||
        table_.velocity.rows() != table_.steps() || table_.acceleration.rows() != table_.steps() ||
        table_.velocity.cols() != axes_count_ || table_.acceleration.cols() != axes_count_ ||
        table_.limits.max_velocity.size() != axes_count_ ||
        table_.limits.max_acceleration.size() != axes_count_ ||
        table_.limits.min_position.size() != axes_count_ || table_.limits.max_position.size() != axes_count_)
      throw std::invalid_argument("plan: inconsistent sizes");
    if (!(table_.limits.end_tolerance > 0 && table_.limits.end_tolerance <= max_end_tolerance_s))
      throw std::invalid_argument("plan: end_tolerance expected > 0 s and <= 0.1 s");
    last_step_ = config.last_step < 0 ? table_.steps() - 1 : std::min(config.last_step, table_.steps() - 1);
    node_axis_.fill(-1);
    axes_.reserve(static_cast<std::size_t>(axes_count_));
    for (int a = 0; a < axes_count_; ++a) {
      const int node = table_.node_id[a];
      if (!valid_node_id(static_cast<unsigned>(node)))
        throw std::invalid_argument("node id of axis " + std::to_string(a) + ": expected 1..127, got " +
                                    std::to_string(node));
      if (node == config.host_node_id)
        throw std::invalid_argument("node id " + std::to_string(node) + " of axis " + std::to_string(a) +
                                    " is the host's own node id");
      if (node_axis_[static_cast<std::size_t>(node)] >= 0)
        throw std::invalid_argument("node id " + std::to_string(node) + " used twice");
      node_axis_[static_cast<std::size_t>(node)] = static_cast<std::int16_t>(a);
      axes_.emplace_back(static_cast<std::uint8_t>(node), config);
    }
    for (const DriveSetup& d : config_.drives) {
      const int a = node_axis_[d.node];
      if (a < 0)
        throw std::invalid_argument("drive setup for node " + std::to_string(d.node) +
                                    ": no axis has that node");
      AxisState& x = axes_[static_cast<std::size_t>(a)];
      if (x.setup)
        throw std::invalid_argument("drive setup for node " + std::to_string(d.node) + " given twice");
      x.setup = &d;
      x.layout = fit_pdo_layout(d.pdo, d.objects);
      check_objects(a, d, x.layout);
    }
    tx_.resize(static_cast<std::size_t>(8 * axes_count_ + 64));
    approach_limits_ = table_.limits;
    for (int a = 0; a < axes_count_; ++a) {
      approach_limits_.max_velocity[a] = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(table_.limits.max_velocity[a] * config.approach_speed_fraction));
      approach_limits_.max_acceleration[a] = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(table_.limits.max_acceleration[a] * config.approach_speed_fraction));
    }
    if (config.motion == MotionMode::continuous) make_streams();
    approach_from_ = Counts::Zero(axes_count_);
    approach_to_ = Counts::Zero(axes_count_);
    approach_velocity_ = Counts::Zero(axes_count_);
    approach_acceleration_ = Counts::Zero(axes_count_);
  }

  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// What the bring-up needs of a drive described by an EDS: the required objects and the PDOs
  /// of its layout; throws std::invalid_argument naming the node, the object and the file.
  void check_objects(int a, const DriveSetup& d, const PdoLayout& layout) const;

  // -------------------------------------------------------------------------------------------
  // Input.

  /// Begins the bring-up.
  void start(std::int64_t now_ns) noexcept {
    if (phase_ != ControllerPhase::idle) return;
    start_ns_ = now_ns;
    next_heartbeat_ns_ = now_ns;
    enqueue(nmt_frame(NmtCommand::enter_pre_operational, 0));
    phase_deadline_ns_ = now_ns + config_.settle_ns;
    set_phase(ControllerPhase::pre_operational, now_ns);
  }

  void receive(const CanFrame& frame, std::int64_t now_ns) noexcept;

  /// An event of the bus backend (an error frame, the connection closing).
  void bus_event(BusEvent event, std::int64_t now_ns) noexcept;

  /// SIGINT / SIGTERM: halt every axis and stop. `why` must be a static string.
  void request_stop(std::int64_t now_ns, const char* why = "") noexcept {
    Fault f;
    f.kind = FaultClass::operator_stop;
    f.detail = why;
    fail(f, now_ns);
  }

  /// With hold_after_step: step `step` is durable; the next one may start (continuous: the
  /// stream may be given steps up to step + lookahead).
  void step_recorded(int step) noexcept {
    if (step > recorded_step_) recorded_step_ = step;
    if (recorded_step_ >= completed_step_) unrecorded_since_ns_ = -1;
  }
  /// The caller could not record a step: halt. `why` must be a static string.
  void history_failed(std::int64_t now_ns, const char* why = "") noexcept {
    Fault f;
    f.kind = FaultClass::history;
    f.detail = why;
    fail(f, now_ns);
  }

  /// Quick stop every axis now (0x02, the fault reaction: ramps down with 0x6085), as an operator
  /// stop. `why` must be a static string.
  void request_quick_stop(std::int64_t now_ns, const char* why = "") noexcept {
    Fault f;
    f.kind = FaultClass::operator_stop;
    f.detail = why;
    fail(f, now_ns, true);
  }

  // -------------------------------------------------------------------------------------------
  // Online waypoints (config.online, continuous; detail/controller_stream.hpp).

  /// One more waypoint (absolute counts per axis): step waypoints(). `full`: push it again
  /// later; `duplicate`: equal to the last one, not a step; `not_streaming`: not now.
  StreamStatus push_waypoint(const Eigen::Ref<const Eigen::VectorXd>& targets) noexcept;
  /// No more waypoints for now: the axes stop at the last one pushed, within the limits.
  void end_waypoints() noexcept;
  /// Brake along the path now, as hard as the limits allow (dead-man released, stale input).
  void halt_motion() noexcept;
  /// Go on along the path after halt_motion().
  void resume_motion() noexcept;
  /// The session is over: the axes stop at the last waypoint; at rest there, disarm -> completed.
  void finish(std::int64_t now_ns) noexcept;
  /// Waypoints so far, the start (step 0) included: the next push is step waypoints().
  int waypoints() const noexcept { return waypoints_; }
  /// Online: the bring-up and step 0 are done and waypoints are taken.
  bool streaming() const noexcept {
    return config_.online && continuous_ && phase_ == ControllerPhase::streaming && completed_step_ >= 0 &&
           !finishing_;
  }

  /// Lets time pass: timeouts, SYNC, heartbeat, the state machine. Call once per cycle.
  ControllerStatus tick(std::int64_t now_ns) noexcept;

  // -------------------------------------------------------------------------------------------
  // Output: the frames to send, oldest first.

  bool tx_pending() const noexcept { return tx_count_ > 0; }
  std::size_t tx_size() const noexcept { return tx_count_; }
  const CanFrame& tx_front() const noexcept { return tx_[tx_head_]; }
  /// The front frame went out.
  void tx_pop(std::int64_t now_ns) noexcept;
  /// The front frame was refused (ENOBUFS / EAGAIN): it stays, to be retried. A refusal more
  /// than tx_deadline_ns after the first one is a fault. Judged on attempts, not on time alone,
  /// so that a host that was descheduled for a while gets its retry before it gives up.
  void tx_blocked(std::int64_t now_ns) noexcept;

  // -------------------------------------------------------------------------------------------
  // Observation.

  ControllerStatus status() const noexcept {
    if (phase_ == ControllerPhase::completed) return ControllerStatus::completed;
    if (phase_ == ControllerPhase::stopped) return ControllerStatus::stopped;
    return ControllerStatus::running;
  }
  ControllerPhase phase() const noexcept { return phase_; }
  const Fault& fault() const noexcept { return fault_; }
  /// The last step completed, -1 for none.
  int completed_step() const noexcept { return completed_step_; }
  /// The step being run (or last run), -1 during the bring-up.
  int step() const noexcept { return step_; }
  int last_step() const noexcept { return last_step_; }
  int axes() const noexcept { return axes_count_; }
  const ControllerStats& stats() const noexcept { return stats_; }
  const ControllerConfig& config() const noexcept { return config_; }
  /// The set-points it runs.
  const SetPointTable& set_points() const noexcept { return table_; }
  /// When the bring-up ended (every drive operation enabled), or -1.
  std::int64_t enabled_ns() const noexcept { return enabled_ns_; }
  std::int64_t start_ns() const noexcept { return start_ns_; }
  /// After a fault: how many axes reported standstill, and whether all did in time.
  int axes_standing_still() const noexcept {
    int n = 0;
    for (const AxisState& x : axes_) n += x.still ? 1 : 0;
    return n;
  }
  bool standstill_confirmed() const noexcept { return standstill_confirmed_; }
  /// The last TPDO1 of an axis.
  std::uint16_t statusword(int axis) const noexcept { return axes_[axis].statusword; }
  std::int32_t position(int axis) const noexcept { return axes_[axis].position; }
  std::uint16_t controlword(int axis) const noexcept { return axes_[axis].controlword; }
  std::uint8_t node(int axis) const noexcept { return axes_[axis].node; }
  /// The heartbeat consumer sub-index of 0x1016 the bring-up chose (0: none).
  std::uint8_t consumer_sub(int axis) const noexcept { return axes_[axis].consumer_sub; }
  /// The PDO layout in use for an axis.
  const PdoLayout& pdo_layout(int axis) const noexcept { return axes_[axis].layout; }
  /// After the bring-up: whether the steps stream in cyclic synchronous position (false: profile
  /// position, asked for or fallen back to).
  bool continuous() const noexcept { return continuous_; }
  /// Continuous: the last set-point sent to an axis (counts), and the stream's time (s).
  std::int64_t set_point(int axis) const noexcept { return axes_[axis].target; }
  /// Continuous: the stream's velocity of an axis at that set-point, counts/s (0 otherwise).
  double set_point_velocity(int axis) const noexcept {
    return active_ && stream_velocity_.size() > axis ? stream_velocity_[axis] : 0.0;
  }
  double stream_time() const noexcept { return active_ ? active_->time() : 0.0; }
  /// Continuous: the stream brakes a halt (operator stop, history failure) along the path.
  bool braking() const noexcept { return braking_; }
  /// Duration of the approach move (approach_start), s.
  double approach_duration() const noexcept { return approach_duration_; }

 private:
  enum class JobCheck : std::uint8_t {
    none,
    device_type,
    mode_display,
    arm_heartbeat,
    velocity,
    acceleration,
    deceleration,
    reaction,         // the fault reaction by SDO (0x6040)
    poll_statusword,  // standstill by SDO: 0x6041
    poll_position,    // ... and 0x6064
    probe,            // a required object, uploaded to see that it exists
    supported_modes,  // 0x6502: profile position (bit 0) must be there
    verify,           // a read-back that must equal the job's value
    error_register,   // 0x1001, reported
    error_code,       // 0x603F, reported
    consumer_count,   // 0x1016:0, then its entries
    consumer_entry,   // 0x1016:n, looking for a free one
    pdo_done,         // the last read-back of a PDO: reported
  };
  struct SdoJob {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 0;
    bool upload = false;
    std::uint32_t value = 0;
    JobCheck check = JobCheck::none;
    bool optional = false;  // absent on the drive (abort 0x06020000 / 0x06090011): skipped
  };
  enum class SetPoint : std::uint8_t { requested, acknowledged, cleared, reached };

  struct AxisState {
    AxisState(std::uint8_t node_id, const ControllerConfig& c) noexcept
        : node(node_id),
          sdo(node_id, c.sdo_timeout_ns),
          heartbeat(node_id, c.drive_heartbeat_ms * 1'000'000ll) {}
    std::uint8_t node;
    SdoClient sdo;
    HeartbeatConsumer heartbeat;
    const DriveSetup* setup = nullptr;
    PdoLayout layout;
    std::array<SdoJob, 96> jobs{};
    std::uint8_t job_count = 0, job_next = 0;
    bool job_issued = false;
    bool armed = false;  // heartbeat watched
    // TPDO1
    bool have_tpdo = false, fresh = false, have_previous = false;
    std::uint16_t statusword = 0;
    std::int32_t position = 0, previous_position = 0;
    std::int64_t tpdo_ns = 0;
    std::uint64_t tpdo_sync = 0;  // SYNCs sent when it arrived
    bool sync_answered = true;
    std::int64_t sync_waiting_since_ns = 0;
    // commands
    std::uint16_t controlword = 0xFFFF;  // unknown: a fault is reset with 0x00 then 0x80
    std::int64_t target = 0;
    std::uint64_t command_sync = 0;  // SYNCs enqueued when the command was enqueued
    // FSA
    bool enabled = false, commanded = false, awaiting = false;
    DriveState expected = DriveState::unknown;
    std::int64_t deadline_ns = 0;
    std::uint8_t fault_resets = 0;  // 0x80 sent in this bring-up: at most one
    // step
    SetPoint set_point = SetPoint::reached;
    bool moves = false;
    // what the drive holds in 0x6081 / 0x6083 / 0x6084
    std::uint32_t velocity = 0, acceleration = 0, deceleration = 0;
    // fault reaction
    bool still = false;
    int quiet = 0;  // consecutive TPDO intervals at most standstill_velocity
    std::int64_t previous_tpdo_ns = 0;
    // ... by SDO, for a drive that is not operational (it ignores RPDO1)
    bool sdo_reaction = false, reacted = false, polled_status = false, polled_position = false;
    bool have_polled = false;
    std::uint16_t polled_statusword = 0;
    std::int32_t polled_position_value = 0, last_polled_position = 0;
    int polled_quiet = 0;
    std::int64_t polled_ns = 0, last_polled_ns = 0;
    std::int64_t poll_due_ns = 0;
    // bring-up
    bool has_deceleration = true;  // 0x6084 (some drives use 0x6083 for both ramps)
    std::int64_t mode_deadline_ns = 0;
    std::uint8_t consumer_count = 0, consumer_sub = 0, consumer_free = 0;
    bool diagnose = false;  // an EMCY came: read 0x1001 / 0x603F and say what they mean
    // continuous
    std::uint32_t modes = 0;  // 0x6502 as read
    bool modes_read = false;
    std::array<std::int32_t, 4> sent{};        // the set-points of the last SYNCs, by SYNC number
    std::array<std::uint64_t, 4> sent_sync{};  // ... and the SYNC each went out after (+1: 0 = none)
  };
  // A waypoint the stream passed: its step (the last of the steps it stands for), the SYNC after
  // which a TPDO confirms it, and whether the axes came to rest on it (then they must be within
  // target_window of it).
  struct Pass {
    int step = 0;
    std::uint64_t sync = 0;
    bool rest = false;
    std::int64_t time_ns = 0;
  };

  // --- helpers ---------------------------------------------------------------------------------

  void set_phase(ControllerPhase phase, std::int64_t now_ns) noexcept {
    phase_ = phase;
    if (observer_) observer_->phase_changed(phase, now_ns);
  }

  // A TPDO1 that answers a SYNC sent after the axis's last command.
  bool evidence(const AxisState& x) const noexcept {
    return x.fresh && x.have_tpdo && x.tpdo_sync > x.command_sync;
  }

  Fault axis_fault(FaultClass kind, int a) const noexcept {
    Fault f;
    f.kind = kind;
    f.axis = a;
    f.node = axes_[a].node;
    return f;
  }

  bool operational_phase() const noexcept {
    return phase_ >= ControllerPhase::starting && phase_ <= ControllerPhase::holding;
  }
  bool stepping_phase() const noexcept {
    return phase_ == ControllerPhase::profiles || phase_ == ControllerPhase::moving ||
           phase_ == ControllerPhase::streaming || phase_ == ControllerPhase::holding;
  }
  std::uint8_t run_mode() const noexcept {
    return static_cast<std::uint8_t>(continuous_ ? operation_mode::cyclic_synchronous_position
                                                 : operation_mode::profile_position);
  }

  // --- frames and time in, frames out (detail/controller_io.hpp) -------------------------------

  void enqueue(const CanFrame& frame) noexcept;
  void command(int a, std::uint16_t controlword, std::int64_t target) noexcept;
  void produce_cyclic(std::int64_t now_ns) noexcept;
  void on_heartbeat(int a, const CanFrame& frame, std::int64_t now_ns) noexcept;
  void on_emcy(int a, const CanFrame& frame, std::int64_t now_ns) noexcept;
  void on_tpdo1(int a, const CanFrame& frame, std::int64_t now_ns) noexcept;
  void watch_heartbeats(std::int64_t now_ns) noexcept;
  void watch_pdos(std::int64_t now_ns) noexcept;

  // --- SDO jobs (detail/controller_sdo_jobs.hpp) -----------------------------------------------

  void add_job(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
               JobCheck check = JobCheck::none, bool upload = false) noexcept;
  bool add_optional(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                    JobCheck check = JobCheck::none, bool upload = false) noexcept;
  void add_pdo(int a, const PdoSequence& sequence) noexcept;
  void finish_heartbeat_jobs(int a) noexcept;
  void skipped(int a, const SdoJob& job, std::uint32_t code) noexcept;
  static bool absent(std::uint32_t abort_code) noexcept;
  bool all_jobs_done() const noexcept;
  void service_sdo(int a, std::int64_t now_ns) noexcept;
  void job_done(int a, const SdoJob& job, std::uint32_t value, std::int64_t now_ns) noexcept;
  void emit_note(const DriveNote& note) noexcept;
  DriveNote axis_note(NoteKind kind, int a, std::uint16_t index, std::uint8_t sub) const noexcept;
  static constexpr std::uint8_t max_consumer_entries = 16;

  // --- bring-up (detail/controller_bring_up.hpp) -----------------------------------------------

  void begin_configuring(std::int64_t now_ns) noexcept;
  void add_identity_jobs(int a) noexcept;
  void add_configuration_jobs(int a) noexcept;
  void decide_motion(std::int64_t now_ns) noexcept;
  void begin_starting(std::int64_t now_ns) noexcept;
  void tick_starting(std::int64_t now_ns) noexcept;
  static DriveState state_after(DriveState state, std::uint16_t word) noexcept;
  Fault enabling_fault(int a, const char* why, std::int64_t now_ns) const noexcept;
  void bring_up_overdue(std::int64_t now_ns) noexcept;
  void tick_enabling(std::int64_t now_ns) noexcept;

  // --- steps (detail/controller_steps.hpp) -----------------------------------------------------

  static std::int64_t to_ns(double s) noexcept;
  static std::int64_t saturating_add(std::int64_t a, std::int64_t b) noexcept;
  void begin_step(int k, std::int64_t now_ns) noexcept;
  void send_set_points(std::int64_t now_ns) noexcept;
  void tick_moving(std::int64_t now_ns) noexcept;
  void complete_step(std::int64_t now_ns) noexcept;
  void advance(std::int64_t now_ns) noexcept;
  void begin_disarming(std::int64_t now_ns, ControllerPhase end) noexcept;
  bool heartbeats_after_last_step() const noexcept;
  void tick_disarming(std::int64_t now_ns) noexcept;

  // --- continuous: the set-point stream (detail/controller_stream.hpp) -------------------------

  void make_streams();
  void begin_streaming(std::int64_t now_ns) noexcept;
  void begin_stream(SetpointStream& stream, const Eigen::Ref<const Eigen::VectorXd>& start) noexcept;
  StreamStatus push_step(const Eigen::Ref<const Eigen::VectorXd>& targets, int step) noexcept;
  void add_pass(int step, bool rest, std::int64_t now_ns) noexcept;
  void feed_rows() noexcept;
  void stream_period(std::int64_t now_ns) noexcept;
  void check_following(int a, std::int64_t now_ns) noexcept;
  bool within_target_window() const noexcept;
  void tick_streaming(std::int64_t now_ns) noexcept;
  void confirm_passes(std::int64_t now_ns) noexcept;
  void complete_through(int step, std::int64_t now_ns) noexcept;
  void begin_braking() noexcept;
  bool tick_braking(std::int64_t now_ns) noexcept;

  // --- fault reactions (detail/controller_fault_reaction.hpp) ----------------------------------

  void fail(Fault f, std::int64_t now_ns, bool quick_stop = false) noexcept;
  void escalate_to_quick_stop(std::int64_t now_ns) noexcept;
  std::uint16_t reaction_controlword() const noexcept;
  void rebooted_while_stopping(int a) noexcept;
  void begin_sdo_reaction(int a) noexcept;
  void add_poll(int a) noexcept;
  static bool stands_still(std::uint16_t word, int quiet, bool halt) noexcept;
  bool slow(std::int32_t from, std::int32_t to, std::int64_t interval_ns) const noexcept;
  void tick_sdo_reaction(int a, bool halt, std::int64_t now_ns) noexcept;
  void diagnose_emcy(int a, std::int64_t now_ns) noexcept;
  void tick_stopping(std::int64_t now_ns) noexcept;

  const SetPointTable table_;  // the steps it runs
  ControllerConfig config_;
  ControllerObserver* observer_;
  int axes_count_ = 0;
  int last_step_ = 0;
  std::array<std::int16_t, 128> node_axis_{};
  std::vector<AxisState> axes_;

  // TX ring.
  std::vector<CanFrame> tx_;
  std::size_t tx_head_ = 0, tx_count_ = 0;
  std::int64_t tx_blocked_since_ns_ = -1;
  std::uint64_t syncs_enqueued_ = 0, syncs_sent_ = 0, start_sync_ = 0, syncs_in_queue_ = 0;

  ControllerPhase phase_ = ControllerPhase::idle;
  ControllerPhase end_phase_ = ControllerPhase::completed;
  Fault fault_;
  ControllerStats stats_;
  BusEvent last_bus_event_ = BusEvent::other;
  std::int64_t now_ns_ = 0, start_ns_ = 0, enabled_ns_ = -1;
  std::int64_t phase_deadline_ns_ = 0, stop_deadline_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0, next_sync_ns_ = 0;
  bool sync_running_ = false, disarm_sent_ = false, standstill_confirmed_ = false;

  int step_ = -1, completed_step_ = -1, recorded_step_ = -1;
  std::int64_t step_started_ns_ = 0, step_budget_ns_ = 0, step_planned_ns_ = 0, completed_ns_ = 0;

  // Continuous (detail/controller_stream.hpp).
  bool continuous_ = false, mode_decided_ = false;
  std::optional<SetpointStream> stream_;    // the steps (plan rows or online waypoints)
  std::optional<SetpointStream> approach_;  // step 0: from where the axes are to the start
  SetpointStream* active_ = nullptr;        // the one streaming now
  Eigen::VectorXd stream_position_, stream_velocity_, start_targets_, row_;
  std::vector<int> waypoint_step_;  // ring: the step each waypoint of the active stream stands for
  std::int64_t stream_pushed_ = 0, stream_passed_ = 0;  // waypoints of the active stream (0 = its start)
  std::vector<Pass> passes_;                            // ring of passes not yet confirmed
  std::size_t pass_head_ = 0, pass_count_ = 0;
  int next_row_ = 1, waypoints_ = 1;
  bool cycle_due_ = false, braking_ = false, finishing_ = false;
  std::int64_t unrecorded_since_ns_ = -1;
  std::uint64_t finish_sync_ = 0;  // online finish: the SYNC after which the axes stand

  DriveLimits approach_limits_;
  Counts approach_from_, approach_to_, approach_velocity_, approach_acceleration_;
  double approach_duration_ = 0;
};

}  // namespace serpentine::canopen

// The definitions of the private parts, one concept each.
#include "serpentine/canopen/detail/controller_bring_up.hpp"
#include "serpentine/canopen/detail/controller_fault_reaction.hpp"
#include "serpentine/canopen/detail/controller_io.hpp"
#include "serpentine/canopen/detail/controller_sdo_jobs.hpp"
#include "serpentine/canopen/detail/controller_steps.hpp"
#include "serpentine/canopen/detail/controller_stream.hpp"
