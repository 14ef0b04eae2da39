#include "bus.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "runner.hpp"

namespace serpentine::can {

namespace {

std::int64_t realtime_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

FrameLog* opened_bus_log = nullptr;  // log_opened_buses

std::string errno_text(int error) { return std::strerror(error); }

bool parse_int(const std::string& text, long& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtol(text.c_str(), &end, 10);
  return errno == 0 && end == text.c_str() + text.size();
}

}  // namespace

BusEvent error_frame_event(const can_frame& record) noexcept {
  const canid_t id = record.can_id;
  const std::uint8_t controller = record.len > 1 ? record.data[1] : 0;
  if (id & CAN_ERR_BUSOFF) return BusEvent::bus_off;
  if (id & CAN_ERR_CRTL) {
    if (controller & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW))
      return BusEvent::controller_overflow;
    if (controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) return BusEvent::error_passive;
    if (controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) return BusEvent::error_warning;
  }
  if (id & (CAN_ERR_PROT | CAN_ERR_BUSERROR)) return BusEvent::protocol_violation;
  if (id & CAN_ERR_ACK) return BusEvent::no_ack;
  if (id & CAN_ERR_TRX) return BusEvent::transceiver;
  if (id & CAN_ERR_RESTARTED) return BusEvent::restarted;
  return BusEvent::other;
}

bool decode_record(const can_frame& record, BusInput& input) noexcept {
  if (record.can_id & CAN_ERR_FLAG) {
    input.is_event = true;
    input.event = error_frame_event(record);
    return true;
  }
  if (record.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) return false;  // CANopen: 11-bit data frames only
  input.is_event = false;
  input.frame.id = record.can_id & CAN_SFF_MASK;
  input.frame.dlc = std::min<std::uint8_t>(record.len, 8);
  input.frame.data = {};
  std::memcpy(input.frame.data.data(), record.data, input.frame.dlc);
  return true;
}

void encode_record(const CanFrame& frame, can_frame& record) noexcept {
  std::memset(&record, 0, sizeof record);
  record.can_id = frame.id & CAN_SFF_MASK;
  record.len = std::min<std::uint8_t>(frame.dlc, 8);
  std::memcpy(record.data, frame.data.data(), record.len);
}

// ---------------------------------------------------------------------------------------------

std::unique_ptr<FdBus> FdBus::from_fd(int fd, std::string& error, TxWait wait) {
  int type = 0;
  socklen_t length = sizeof type;
  if (fcntl(fd, F_GETFD) < 0) {
    error = "fd:" + std::to_string(fd) + ": not an open file descriptor (" + errno_text(errno) + ")";
    return nullptr;
  }
  if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &length) < 0) {
    error = "fd:" + std::to_string(fd) + ": not a socket (" + errno_text(errno) + ")";
    return nullptr;
  }
  if (type != SOCK_SEQPACKET) {
    error = "fd:" + std::to_string(fd) +
            ": expected a SOCK_SEQPACKET socket (socketpair(AF_UNIX, SOCK_SEQPACKET))";
    return nullptr;
  }
  const int flags = fcntl(fd, F_GETFL);
  if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    error = "fd:" + std::to_string(fd) + ": cannot make it non-blocking (" + errno_text(errno) + ")";
    return nullptr;
  }
  // About ten 16-byte records fit (the kernel doubles the value and charges each record's
  // buffer overhead): the TX queue of a CAN interface with txqueuelen 10.
  const int send_buffer = 4096;
  setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &send_buffer, sizeof send_buffer);
  return std::unique_ptr<FdBus>(new FdBus(fd, false, wait, "fd:" + std::to_string(fd)));
}

std::unique_ptr<FdBus> FdBus::socketcan(const std::string& interface, std::string& error) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
      error = "SocketCAN is not available on this machine: socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " +
              errno_text(e) +
              " (no AF_CAN in this kernel; load the can and can_raw modules, or use --bus fd:N with "
              "serpentine-can-sim, or --dry-run)";
    else
      error = "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(e);
    return nullptr;
  }
  const can_err_mask_t errors = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
                                CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors) < 0) {
    error = "setsockopt(CAN_RAW_ERR_FILTER) failed: " + errno_text(errno);
    close(fd);
    return nullptr;
  }
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    error = "socketcan:" + interface + ": expected an interface name of 1 to 15 characters";
    close(fd);
    return nullptr;
  }
  const unsigned index = if_nametoindex(interface.c_str());
  if (index == 0) {
    error = "socketcan:" + interface + ": no such interface (" + errno_text(errno) + ")";
    close(fd);
    return nullptr;
  }
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) < 0) {
    error = "socketcan:" + interface + ": bind failed: " + errno_text(errno);
    close(fd);
    return nullptr;
  }
  return std::unique_ptr<FdBus>(new FdBus(fd, true, TxWait::retry, "socketcan:" + interface));
}

FdBus::~FdBus() {
  if (owned_) close(fd_);
}

std::size_t FdBus::receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept {
  (void)now_ns;
  std::size_t n = 0;
  while (n < capacity) {
    can_frame record;
    const ssize_t got = recv(fd_, &record, sizeof record, MSG_DONTWAIT);
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
      errno_ = errno;
      if (!closed_reported_) {
        closed_reported_ = true;
        out[n].is_event = true;
        out[n].event = errno == ECONNRESET ? BusEvent::closed : BusEvent::io_error;
        ++n;
      }
      break;
    }
    if (got == 0) {  // SEQPACKET: the peer closed
      if (!closed_reported_) {
        closed_reported_ = true;
        out[n].is_event = true;
        out[n].event = BusEvent::closed;
        ++n;
      }
      break;
    }
    if (got != static_cast<ssize_t>(sizeof record)) {
      ++skipped_;  // not a classical CAN record (a CAN FD frame, a bad peer)
      continue;
    }
    if (decode_record(record, out[n]))
      ++n;
    else
      ++skipped_;
  }
  return n;
}

SendResult FdBus::send(const CanFrame& frame, std::int64_t now_ns) noexcept {
  (void)now_ns;
  can_frame record;
  encode_record(frame, record);
  while (true) {
    const ssize_t sent = ::send(fd_, &record, sizeof record, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (sent == static_cast<ssize_t>(sizeof record)) return SendResult::sent;
    if (sent < 0 && errno == EINTR) continue;
    errno_ = sent < 0 ? errno : EMSGSIZE;
    if (sent < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK))
      return SendResult::would_block;
    return SendResult::failed;
  }
}

bool FdBus::wait_writable(std::int64_t deadline_ns) noexcept {
  const std::int64_t now = monotonic_ns(), left = deadline_ns - now;
  if (left <= 0) return false;
  if (wait_ == TxWait::retry) {
    const std::int64_t wake = now + std::min<std::int64_t>(left, 100'000);
    const timespec at{static_cast<time_t>(wake / 1'000'000'000), static_cast<long>(wake % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
    }
    return monotonic_ns() < deadline_ns;
  }
  pollfd p{fd_, POLLOUT, 0};
  timespec timeout{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
  const int ready = ppoll(&p, 1, &timeout, nullptr);
  return ready > 0 && (p.revents & POLLOUT);
}

// ---------------------------------------------------------------------------------------------

std::size_t SimulatedBus::receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept {
  const std::size_t n = network_.collect(now_ns, scratch_.data(), std::min(capacity, scratch_.size()));
  for (std::size_t i = 0; i < n; ++i) {
    out[i].is_event = false;
    out[i].frame = scratch_[i];
  }
  return n;
}

SendResult SimulatedBus::send(const CanFrame& frame, std::int64_t now_ns) noexcept {
  return network_.send(frame, now_ns) == canopen::TxStatus::sent ? SendResult::sent : SendResult::would_block;
}

// ---------------------------------------------------------------------------------------------

LoggedBus::LoggedBus(std::unique_ptr<Bus> inner, FrameLog& log) noexcept
    : inner_(std::move(inner)), log_(log), unix_minus_monotonic_ns_(realtime_ns() - monotonic_ns()) {}

std::size_t LoggedBus::receive(BusInput* out, std::size_t capacity, std::int64_t now_ns) noexcept {
  const std::size_t n = inner_->receive(out, capacity, now_ns);
  for (std::size_t i = 0; i < n; ++i)
    if (!out[i].is_event) log_.write(out[i].frame, now_ns + unix_minus_monotonic_ns_);
  errno_ = inner_->last_errno();
  return n;
}

SendResult LoggedBus::send(const CanFrame& frame, std::int64_t now_ns) noexcept {
  const SendResult result = inner_->send(frame, now_ns);
  if (result == SendResult::sent) log_.write(frame, now_ns + unix_minus_monotonic_ns_);
  errno_ = inner_->last_errno();
  return result;
}

void log_opened_buses(FrameLog* log) noexcept { opened_bus_log = log; }

namespace {

std::unique_ptr<Bus> logged(std::unique_ptr<Bus> bus) {
  if (!bus || !opened_bus_log) return bus;
  return std::make_unique<LoggedBus>(std::move(bus), *opened_bus_log);
}

}  // namespace

std::unique_ptr<Bus> open_bus(const std::string& spec, std::string& error, bool& unavailable) {
  unavailable = false;
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon),
                    rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "socketcan" && colon != std::string::npos) {
    std::unique_ptr<FdBus> bus = FdBus::socketcan(rest, error);
    unavailable = !bus;
    return logged(std::move(bus));
  }
  if (kind == "fd" && colon != std::string::npos) {
    long fd = -1;
    if (!parse_int(rest, fd) || fd < 0 || fd > 1'000'000) {
      error = "--bus " + spec + ": expected fd:N with N a file descriptor number";
      return nullptr;
    }
    std::unique_ptr<FdBus> bus = FdBus::from_fd(static_cast<int>(fd), error);
    unavailable = !bus;
    return logged(std::move(bus));
  }
  error = "--bus " + spec + ": expected socketcan:IFACE (e.g. socketcan:can0) or fd:N";
  return nullptr;
}

}  // namespace serpentine::can
