#pragma once
// The drive side of the PDOs (CiA 301 §7.2.2 and §7.4.8), for the drive simulator: four RPDOs
// and four TPDOs whose communication (0x1400.., 0x1800..) and mapping (0x1600.., 0x1A00..)
// parameters a master writes by SDO, with the rules a real drive enforces:
// - the mapping of a PDO changes only while the PDO is not valid (COB-ID bit 31) and, entry by
//   entry, only while its sub 0 is 0 (else abort 0x06040043 / 0x06010000 on the real ones);
// - sub 0 = n checks entries 1..n: each must be a mappable object of the right length (abort
//   0x06040041) and all of them together at most 64 bits (abort 0x06040042);
// - the CAN-ID of a valid PDO cannot change (abort 0x06090030), reserved transmission types are
//   refused (abort 0x06090030).
// A drive starts from a factory map (`PdoMap::factory`, like the real drives', unlike what the
// controller uses) or, for the simulator's own tests, the map the controller writes.
//
// Nothing allocates and nothing throws.

#include <array>
#include <cstddef>
#include <cstdint>

#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/pdo_config.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::canopen {

enum class PdoMap : std::uint8_t {
  /// As drives ship: RPDO1 = controlword only, RPDO2 = controlword + mode, RPDO3 = controlword +
  /// target position, RPDO4 off; TPDO1 = statusword only, TPDO2 = statusword + mode display (both
  /// type 255, on change), TPDO3 = statusword + position (SYNC) off, TPDO4 off.
  factory,
  /// What the controller writes (pdo_config.hpp): RPDO1 = controlword + target position (255),
  /// TPDO1 = statusword + position actual on every SYNC, the rest off.
  serpentine,
};

inline const char* pdo_map_name(PdoMap map) noexcept {
  return map == PdoMap::factory ? "factory" : "serpentine";
}

struct PdoChannel {
  std::uint32_t cob_id = pdo::not_valid;
  std::uint8_t transmission = 255;
  std::uint8_t count = 0;
  std::array<std::uint32_t, 8> entries{};
  std::uint8_t syncs = 0;  // TPDO: SYNCs since the last transmission
  bool sent = false;       // TPDO on change: something was sent
  CanFrame last{};         // ... and what
  bool valid() const noexcept { return !(cob_id & pdo::not_valid); }
  std::uint32_t can_id() const noexcept { return cob_id & 0x7FF; }
  /// Bytes the mapped objects take.
  std::size_t bytes() const noexcept {
    std::size_t bits = 0;
    for (std::size_t k = 0; k < count; ++k) bits += entries[k] & 0xFF;
    return bits / 8;
  }
};

/// The mappable objects of the simulator, with their lengths in bits; `receive` for RPDOs.
struct MappableObject {
  std::uint16_t index;
  std::uint8_t bits;
  bool receive;
};
inline constexpr MappableObject mappable_objects[] = {
    {0x6040, 16, true},  {0x6060, 8, true},  {0x607A, 32, true},  {0x6081, 32, true},
    {0x6041, 16, false}, {0x6061, 8, false}, {0x6064, 32, false}, {0x1001, 8, false},
};

class DrivePdoSet {
 public:
  void reset(std::uint8_t node, PdoMap map) noexcept {
    for (PdoChannel& c : rpdo_) c = PdoChannel{};
    for (PdoChannel& c : tpdo_) c = PdoChannel{};
    for (int n = 1; n <= 4; ++n) {
      rpdo_[n - 1].cob_id = cob::rpdo(n, node) | pdo::not_valid;
      tpdo_[n - 1].cob_id = cob::tpdo(n, node) | pdo::not_valid;
    }
    const auto set = [](PdoChannel& c, bool valid, std::uint8_t type,
                        std::initializer_list<std::uint32_t> e) {
      if (valid) c.cob_id &= ~pdo::not_valid;
      c.transmission = type;
      c.count = 0;
      for (const std::uint32_t entry : e) c.entries[c.count++] = entry;
    };
    using pdo::map_entry;
    if (map == PdoMap::serpentine) {
      set(rpdo_[0], true, 255, {pdo::rpdo_entries[0], pdo::rpdo_entries[1]});
      set(tpdo_[0], true, 1, {pdo::tpdo_entries[0], pdo::tpdo_entries[1]});
      return;
    }
    set(rpdo_[0], true, 255, {map_entry(0x6040, 0, 16)});
    set(rpdo_[1], true, 255, {map_entry(0x6040, 0, 16), map_entry(0x6060, 0, 8)});
    set(rpdo_[2], true, 255, {map_entry(0x6040, 0, 16), map_entry(0x607A, 0, 32)});
    set(tpdo_[0], true, 255, {map_entry(0x6041, 0, 16)});
    set(tpdo_[1], true, 255, {map_entry(0x6041, 0, 16), map_entry(0x6061, 0, 8)});
    set(tpdo_[2], false, 1, {map_entry(0x6041, 0, 16), map_entry(0x6064, 0, 32)});
  }

  /// Whether `index` is a PDO parameter object.
  static bool owns(std::uint16_t index) noexcept {
    return index >= 0x1400 && index < 0x1C00 && slot(index) >= 0;
  }

  /// Size in bytes and access of a PDO parameter sub-object; 0 with `abort` set if there is none.
  static std::uint8_t size_of(std::uint16_t index, std::uint8_t sub, bool& writable,
                              std::uint32_t& abort) noexcept {
    const bool mapping = (index & 0x0200) != 0;
    writable = sub != 0 || mapping;
    if (mapping) {
      if (sub > 8) return abort = sdo_abort::no_sub_index, 0;
      return sub == 0 ? 1 : 4;
    }
    if (sub > 2) return abort = sdo_abort::no_sub_index, 0;
    return sub == 0 ? 1 : sub == 1 ? 4 : 1;
  }

  std::uint32_t read(std::uint16_t index, std::uint8_t sub) const noexcept {
    const PdoChannel& c = channel(index);
    if (index & 0x0200) return sub == 0 ? c.count : c.entries[sub - 1];
    return sub == 0 ? 2u : sub == 1 ? c.cob_id : c.transmission;
  }

  /// 0 when taken, else the abort code.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) noexcept {
    PdoChannel& c = channel(index);
    const bool receive = index < 0x1800;
    if (index & 0x0200) {                                          // mapping
      if (c.valid()) return sdo_abort::parameter_incompatibility;  // disable the PDO first
      if (sub == 0) {
        if (value > 8) return sdo_abort::pdo_length;
        std::size_t bits = 0;
        for (std::size_t k = 0; k < value; ++k) {
          const std::uint32_t e = c.entries[k];
          if (!mappable(e, receive)) return sdo_abort::cannot_map;
          bits += e & 0xFF;
        }
        if (bits > 64) return sdo_abort::pdo_length;
        c.count = static_cast<std::uint8_t>(value);
        return 0;
      }
      if (c.count != 0) return sdo_abort::parameter_incompatibility;  // sub 0 = 0 first
      if (!mappable(value, receive)) return sdo_abort::cannot_map;
      c.entries[sub - 1] = value;
      return 0;
    }
    if (sub == 1) {
      if (value & 0x3FFFF800u) return sdo_abort::value_range;  // 29-bit ids, RTR: not supported
      if (c.valid() && !(value & pdo::not_valid) && (value & 0x7FF) != c.can_id())
        return sdo_abort::value_range;  // a valid PDO keeps its CAN-ID
      c.cob_id = value & (pdo::not_valid | 0x7FF);
      c.sent = false;
      c.syncs = 0;
      return 0;
    }
    if (value > 255 || (receive ? (value > 240 && value < 254) : (value > 240 && value < 252)))
      return sdo_abort::value_range;
    c.transmission = static_cast<std::uint8_t>(value);
    c.syncs = 0;
    return 0;
  }

  /// The valid RPDO with this CAN-ID, or null.
  const PdoChannel* rpdo_for(std::uint32_t id) const noexcept {
    for (const PdoChannel& c : rpdo_)
      if (c.valid() && c.can_id() == id) return &c;
    return nullptr;
  }
  std::array<PdoChannel, 4>& tpdos() noexcept { return tpdo_; }
  const PdoChannel& rpdo(int number) const noexcept { return rpdo_[static_cast<std::size_t>(number - 1)]; }
  const PdoChannel& tpdo(int number) const noexcept { return tpdo_[static_cast<std::size_t>(number - 1)]; }

 private:
  static int slot(std::uint16_t index) noexcept {
    const int low = index & 0x01FF;
    return low < 4 ? low : -1;
  }
  PdoChannel& channel(std::uint16_t index) noexcept {
    return (index < 0x1800 ? rpdo_ : tpdo_)[static_cast<std::size_t>(slot(index))];
  }
  const PdoChannel& channel(std::uint16_t index) const noexcept {
    return (index < 0x1800 ? rpdo_ : tpdo_)[static_cast<std::size_t>(slot(index))];
  }
  static bool mappable(std::uint32_t entry, bool receive) noexcept {
    for (const MappableObject& m : mappable_objects)
      if (m.receive == receive && entry == pdo::map_entry(m.index, 0, m.bits)) return true;
    return false;
  }

  std::array<PdoChannel, 4> rpdo_{}, tpdo_{};
};

}  // namespace serpentine::canopen
