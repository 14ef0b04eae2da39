#pragma once
// What a simulated drive starts with, what `receive` answers and what it counts
// (drive_simulator.hpp, docs/design.md §10.2). Apart from the simulator so that the command line of
// the socketpair simulator and the bindings can build one without the whole drive.

#include <cstdint>
#include <limits>

#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/drive_pdos.hpp"

namespace serpentine::canopen {

/// Everything a drive starts with (and returns to on an NMT reset node or a reboot).
struct DriveConfig {
  std::uint8_t node_id = 1;
  std::uint32_t device_type = 0x00020192;  ///< CiA 402 (0x0192), servo drive (0x02)
  std::uint16_t heartbeat_producer_ms = 0;
  std::uint32_t consumer_heartbeat = 0;  ///< 0x1016:1, node << 16 | ms; 0 = not monitored
  std::int8_t mode_of_operation = operation_mode::none;
  std::int32_t initial_position = 0;               ///< counts; kept over reboots (an absolute encoder)
  std::uint32_t profile_velocity = 100'000;        ///< counts/s
  std::uint32_t profile_acceleration = 1'000'000;  ///< counts/s^2
  std::uint32_t profile_deceleration = 1'000'000;  ///< counts/s^2
  std::uint32_t max_profile_velocity = 10'000'000;
  std::uint32_t quick_stop_deceleration = 10'000'000;
  std::uint32_t following_error_window = 10'000;  ///< counts; 0xFFFFFFFF switches monitoring off
  std::uint32_t position_window = 0;              ///< |actual - target| for target reached
  std::int32_t min_position_limit = std::numeric_limits<std::int32_t>::min();
  std::int32_t max_position_limit = std::numeric_limits<std::int32_t>::max();
  std::int64_t fault_reaction_ns = 1'000'000;   ///< time spent in fault reaction active
  std::uint8_t consumer_entries = 2;            ///< 0x1016:0 (1..4)
  std::uint32_t other_consumer = 0;             ///< 0x1016:2 as shipped (another node watched)
  PdoMap pdo_map = PdoMap::factory;             ///< the PDOs it starts with
  std::uint32_t supported_modes = 0x1;          ///< 0x6502: profile position only (0x81: and CSP)
  std::uint8_t interpolation_period_value = 1;  ///< 0x60C2:1 (CSP)
  std::int8_t interpolation_period_index = -3;  ///< 0x60C2:2: the period is value x 10^index s
  std::int64_t mode_switch_ns = 0;              ///< 0x6061 follows 0x6060 this much later
  /// Objects this drive lacks (abort 0x06020000), e.g. 0x607F and 0x605A; 0 = unused slot.
  std::array<std::uint16_t, 8> absent_objects{};
  /// 0x1018:1..4 vendor-ID, product code, revision, serial (0: the node id). Vendor 0 is
  /// unassigned in CiA's list: nobody's drive.
  std::array<std::uint32_t, 4> identity{0x00000000, 0x53494D01, 0x00010000, 0};
};

/// What became of a frame offered to `receive`.
enum class ReceiveStatus : std::uint8_t {
  accepted,       ///< for this drive, and taken
  ignored,        ///< not for this drive (another node's SDO, a TPDO, ...), or the drive is off
  dropped,        ///< for this drive but lost: injected with drop_next_frames()
  tx_queue_full,  ///< refused before it left the host: injected with push_back_next_frames(); retry
};

inline const char* receive_status_name(ReceiveStatus status) noexcept {
  switch (status) {
    case ReceiveStatus::accepted:
      return "accepted";
    case ReceiveStatus::ignored:
      return "ignored";
    case ReceiveStatus::dropped:
      return "dropped";
    case ReceiveStatus::tx_queue_full:
      return "TX queue full";
  }
  return "?";
}

struct DriveCounters {
  std::uint32_t frames_accepted = 0;
  std::uint32_t frames_dropped = 0;
  std::uint32_t frames_pushed_back = 0;
  std::uint32_t malformed_frames = 0;  ///< NMT or SDO frames of the wrong length
  std::uint32_t sdo_requests = 0;
  std::uint32_t sdo_aborts = 0;  ///< aborts this drive sent
  std::uint32_t syncs = 0;
  std::uint32_t rpdos = 0;
  std::uint32_t emcys = 0;
  std::uint32_t heartbeats = 0;
  std::uint32_t boot_ups = 0;
  std::uint32_t outbox_overflows = 0;  ///< frames lost because nobody collected
};

}  // namespace serpentine::canopen
