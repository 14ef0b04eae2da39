#pragma once
// Bus backends of serpentine-can (docs/design.md §10.3): the frames the controller sends and receives,
// carried as Linux `struct can_frame` records (16 bytes: can_id, len, 3 pad bytes, data[8]).
//
//   socketcan:IFACE   socket(PF_CAN, SOCK_RAW, CAN_RAW) bound to IFACE, error frames enabled
//   fd:N              an already open socketpair(AF_UNIX, SOCK_SEQPACKET) end carrying the same
//                     records, with serpentine-can-sim (or a test) on the other end
//   (in process)      a DriveNetwork of simulated drives, for --dry-run and tests
//   (logged)          any of the above, every frame it sends and receives also written to a
//                     candump log (serpentine-can --log FILE)
//
// The fd backend shrinks the socket's send buffer to about ten records, so that a peer that
// stops reading makes sends fail with EAGAIN as soon as a CAN interface's TX queue (txqueuelen
// 10) would answer ENOBUFS. Error frames (CAN_ERR_FLAG) become BusEvents on either fd backend.
// After setup nothing here allocates; receive and send never block.

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/frame.hpp"

namespace serpentine::can {

class FrameLog;  // runner.hpp
using canopen::BusEvent;
using canopen::CanFrame;

enum class SendResult : std::uint8_t {
  sent,
  would_block,  ///< ENOBUFS or EAGAIN: the queue is full, try again
  failed,       ///< anything else (the peer went away, ...)
};

/// A frame, or an event of the bus (from an error frame, or the connection ending).
struct BusInput {
  bool is_event = false;
  CanFrame frame{};
  BusEvent event = BusEvent::other;
};

/// 16-byte record -> frame or event. False for records to skip (extended or remote frames).
bool decode_record(const can_frame& record, BusInput& input) noexcept;
/// Frame -> 16-byte record.
void encode_record(const CanFrame& frame, can_frame& record) noexcept;
/// The most severe condition an error frame reports.
BusEvent error_frame_event(const can_frame& record) noexcept;

class Bus {
 public:
  virtual ~Bus() = default;
  virtual const char* description() const noexcept = 0;
  /// What is available now, at most `capacity` inputs; never blocks.
  virtual std::size_t receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept = 0;
  virtual SendResult send(const CanFrame& frame, std::int64_t now_ns) noexcept = 0;
  /// Blocks until a send may succeed or CLOCK_MONOTONIC reaches `deadline_ns`; false on timeout.
  virtual bool wait_writable(std::int64_t deadline_ns) noexcept = 0;
  /// For an in-process bus: lets time pass on the far side.
  virtual void advance(std::int64_t now_ns) noexcept { (void)now_ns; }
  /// errno of the last failure.
  int last_errno() const noexcept { return errno_; }

 protected:
  int errno_ = 0;
};

/// A file descriptor carrying can_frame records (SocketCAN raw socket or SEQPACKET socketpair).
class FdBus final : public Bus {
 public:
  /// How a full TX queue is waited out. A socketpair's POLLOUT says exactly when a record fits
  /// again. A SocketCAN socket's POLLOUT tracks its socket buffer, not the interface queue that
  /// ENOBUFS comes from: it reports room at once while the queue stays full, so polling would
  /// spin. There the loop retries after a short sleep, to the controller's TX deadline (the
  /// fault "TX queue full" when a frame is still refused then).
  enum class TxWait { poll, retry };
  /// `fd:N`: checks that N is an open SOCK_SEQPACKET socket, makes it non-blocking and gives it
  /// a TX queue of about ten frames. Null with `error` set on failure. `wait` is for tests of
  /// the SocketCAN behaviour on a socketpair.
  static std::unique_ptr<FdBus> from_fd(int fd, std::string& error, TxWait wait = TxWait::poll);
  /// `socketcan:IFACE`. Null with `error` set (a clear message when AF_CAN is unavailable).
  static std::unique_ptr<FdBus> socketcan(const std::string& interface, std::string& error);
  ~FdBus() override;

  const char* description() const noexcept override { return description_.c_str(); }
  std::size_t receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept override;
  SendResult send(const CanFrame& frame, std::int64_t now_ns) noexcept override;
  /// poll: blocks until a record fits or the deadline (false then). retry: sleeps one retry
  /// interval (100 us, or to the deadline) and says whether the deadline is still ahead.
  bool wait_writable(std::int64_t deadline_ns) noexcept override;
  int fd() const noexcept { return fd_; }
  std::uint64_t skipped_records() const noexcept { return skipped_; }

 private:
  FdBus(int fd, bool owned, TxWait wait, std::string description)
      : fd_(fd), owned_(owned), wait_(wait), description_(std::move(description)) {}
  int fd_;
  bool owned_;
  TxWait wait_;
  std::string description_;
  bool closed_reported_ = false;
  std::uint64_t skipped_ = 0;
};

/// The in-process bus of --dry-run: every frame goes to a DriveNetwork.
class SimulatedBus final : public Bus {
 public:
  explicit SimulatedBus(canopen::DriveNetwork& network) noexcept : network_(network) {}
  const char* description() const noexcept override { return "in-process simulated drives"; }
  std::size_t receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept override;
  SendResult send(const CanFrame& frame, std::int64_t now_ns) noexcept override;
  bool wait_writable(std::int64_t deadline_ns) noexcept override {
    (void)deadline_ns;
    return false;
  }
  void advance(std::int64_t now_ns) noexcept override { network_.tick(now_ns); }

 private:
  canopen::DriveNetwork& network_;
  std::array<CanFrame, 64> scratch_{};
};

/// A bus that writes every frame `inner` sends or receives to `log` (candump -l lines, dated
/// by the wall clock: the loop's CLOCK_MONOTONIC time plus the offset to CLOCK_REALTIME taken
/// when it was made, so the lines compare with candump's and the history's). Events are not
/// frames and are not logged. Writes go to the log's 1 MiB buffer; nothing allocates.
class LoggedBus final : public Bus {
 public:
  LoggedBus(std::unique_ptr<Bus> inner, FrameLog& log) noexcept;
  const char* description() const noexcept override { return inner_->description(); }
  std::size_t receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept override;
  SendResult send(const CanFrame& frame, std::int64_t now_ns) noexcept override;
  bool wait_writable(std::int64_t deadline_ns) noexcept override {
    return inner_->wait_writable(deadline_ns);
  }
  void advance(std::int64_t now_ns) noexcept override { inner_->advance(now_ns); }

 private:
  std::unique_ptr<Bus> inner_;
  FrameLog& log_;
  std::int64_t unix_minus_monotonic_ns_;
};

/// serpentine-can --log FILE: from now on open_bus wraps every bus it opens in a LoggedBus
/// writing to `log` (null: none). The caller keeps `log` open until the buses are gone.
void log_opened_buses(FrameLog* log) noexcept;

/// "socketcan:IFACE" or "fd:N". Null with `error` set; `unavailable` tells a missing facility
/// (no AF_CAN, no such interface) from a malformed spec.
std::unique_ptr<Bus> open_bus(const std::string& spec, std::string& error, bool& unavailable);

}  // namespace serpentine::can
