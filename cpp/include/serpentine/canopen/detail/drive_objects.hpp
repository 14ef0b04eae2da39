#pragma once
// The simulated drive's object dictionary (drive_simulator.hpp, docs/design.md §10.2): which
// objects it has, their size and access, so that the SDO server aborts as a real drive does.

#include <cstdint>

#include "serpentine/canopen/drive_pdos.hpp"

namespace serpentine::canopen {

namespace detail {

enum class Access : std::uint8_t { read_only, read_write };

struct ObjectEntry {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;  // bytes
  Access access;
};

// The object dictionary subset the simulator serves.
inline constexpr ObjectEntry drive_objects[] = {
    {0x1000, 0, 4, Access::read_only},   // device type
    {0x1001, 0, 1, Access::read_only},   // error register
    {0x1016, 0, 1, Access::read_only},   // consumer heartbeat time: number of entries
    {0x1016, 1, 4, Access::read_write},  // consumer heartbeat time 1..4: node << 16 | ms
    {0x1016, 2, 4, Access::read_write}, {0x1016, 3, 4, Access::read_write},
    {0x1016, 4, 4, Access::read_write}, {0x1017, 0, 2, Access::read_write},  // producer heartbeat time, ms
    {0x1018, 0, 1, Access::read_only},                                       // identity: number of entries
    {0x1018, 1, 4, Access::read_only},  {0x1018, 2, 4, Access::read_only},   // vendor-ID, product code
    {0x1018, 3, 4, Access::read_only},  {0x1018, 4, 4, Access::read_only},   // revision, serial number
    {0x603F, 0, 2, Access::read_only},                                       // error code (the last fault's)
    {0x6007, 0, 2, Access::read_write},                                      // abort connection option code
    {0x6040, 0, 2, Access::read_write},                                      // controlword
    {0x6041, 0, 2, Access::read_only},                                       // statusword
    {0x605A, 0, 2, Access::read_write},                                      // quick stop option code
    {0x6060, 0, 1, Access::read_write},                                      // modes of operation
    {0x6061, 0, 1, Access::read_only},                                       // modes of operation display
    {0x6064, 0, 4, Access::read_only},                                       // position actual value
    {0x6065, 0, 4, Access::read_write},                                      // following error window
    {0x6067, 0, 4, Access::read_write},                                      // position window
    {0x607A, 0, 4, Access::read_write},                                      // target position
    {0x607D, 0, 1, Access::read_only},   // software position limit: number of entries
    {0x607D, 1, 4, Access::read_write},  // min position limit
    {0x607D, 2, 4, Access::read_write},  // max position limit
    {0x607F, 0, 4, Access::read_write},  // max profile velocity
    {0x6081, 0, 4, Access::read_write},  // profile velocity
    {0x6083, 0, 4, Access::read_write},  // profile acceleration
    {0x6084, 0, 4, Access::read_write},  // profile deceleration
    {0x6085, 0, 4, Access::read_write},  // quick stop deceleration
    {0x60C2, 0, 1, Access::read_only},   // interpolation time period: number of entries
    {0x60C2, 1, 1, Access::read_write},  // interpolation time period value
    {0x60C2, 2, 1, Access::read_write},  // interpolation time index (10^index s)
    {0x6502, 0, 4, Access::read_only},   // supported drive modes
};

// The entry, or null with the abort code that says why there is none.
inline const ObjectEntry* find_drive_object(std::uint16_t index, std::uint8_t sub,
                                            std::uint32_t& abort) noexcept {
  if (DrivePdoSet::owns(index)) {  // one shared entry per shape: the PDO set knows the rest
    bool writable = false;
    const std::uint8_t size = DrivePdoSet::size_of(index, sub, writable, abort);
    static constexpr ObjectEntry shapes[] = {{0x1400, 0, 1, Access::read_only},
                                             {0x1400, 1, 4, Access::read_write},
                                             {0x1400, 2, 1, Access::read_write},
                                             {0x1600, 0, 1, Access::read_write}};
    if (size == 0) return nullptr;
    if (!writable) return &shapes[0];
    return size == 4 ? &shapes[1] : (index & 0x0200) ? &shapes[3] : &shapes[2];
  }
  bool index_exists = false;
  for (const ObjectEntry& entry : drive_objects) {
    if (entry.index != index) continue;
    index_exists = true;
    if (entry.sub == sub) return &entry;
  }
  abort = index_exists ? sdo_abort::no_sub_index : sdo_abort::no_object;
  return nullptr;
}

}  // namespace detail

}  // namespace serpentine::canopen
