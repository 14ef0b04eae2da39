#pragma once
// The PDOs the controller uses, and how a bring-up writes them (docs/design.md §9). Real drives ship
// other factory maps (RPDO1 with 0x60FF only, TPDO1 with the statusword alone, transmission type
// 254 or 255, PDOs disabled), so the controller never assumes one: in pre-operational it writes
// the communication and mapping parameters of one RPDO and one TPDO per drive by SDO, the order
// CiA 301 prescribes, then reads them back.
//
//   RPDO n (host -> drive): 0x6040 controlword (16 bit), 0x607A target position (32 bit)
//   TPDO n (drive -> host): 0x6041 statusword (16 bit), 0x6064 position actual (32 bit)
//
// Per PDO (communication 0x1400/0x1800 + n-1, mapping 0x1600/0x1A00 + n-1):
//   1. comm:1 = COB-ID | 0x80000000   (bit 31: PDO not valid, so the mapping may change)
//   2. map:0  = 0                     (no entries: the mapping may be written)
//   3. map:1, map:2 = the entries     (index << 16 | sub << 8 | bit length)
//   4. map:0  = 2
//   5. comm:2 = transmission type     (TPDO: 1..240 = every n-th SYNC; RPDO: 255 = at once)
//   6. comm:1 = COB-ID                (valid again)
// then comm:1, comm:2, map:0, map:1, map:2 are uploaded and compared. The COB-IDs are those of
// the predefined connection set (0x200/0x300/0x400/0x500 + node, 0x180/... + node), so that every
// frame of every node is told apart by its function code.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "serpentine/canopen/frame.hpp"

namespace serpentine::canopen {

namespace pdo {
inline constexpr std::uint32_t not_valid = 0x80000000u;  ///< COB-ID bit 31
inline constexpr std::uint16_t rpdo_communication = 0x1400;
inline constexpr std::uint16_t rpdo_mapping = 0x1600;
inline constexpr std::uint16_t tpdo_communication = 0x1800;
inline constexpr std::uint16_t tpdo_mapping = 0x1A00;
/// A mapping entry: index << 16 | sub << 8 | length in bits.
constexpr std::uint32_t map_entry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) noexcept {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(sub) << 8 | bits;
}
inline constexpr std::array<std::uint32_t, 2> rpdo_entries{map_entry(0x6040, 0, 16),
                                                           map_entry(0x607A, 0, 32)};
inline constexpr std::array<std::uint32_t, 2> tpdo_entries{map_entry(0x6041, 0, 16),
                                                           map_entry(0x6064, 0, 32)};
inline constexpr std::uint8_t asynchronous = 255;  ///< RPDO: taken on arrival
}  // namespace pdo

/// Which PDOs of a drive the controller uses, and how they are transmitted.
struct PdoLayout {
  std::uint8_t rpdo = 1;                               ///< RPDO number 1..4: controlword + target
  std::uint8_t tpdo = 1;                               ///< TPDO number 1..4: statusword + position
  std::uint8_t rpdo_transmission = pdo::asynchronous;  ///< 0x1400+n-1 sub 2: 0..240, 254 or 255
  std::uint8_t tpdo_transmission = 1;                  ///< 0x1800+n-1 sub 2: 1..240 (every n-th SYNC)
  bool disable_other_tpdos = true;                     ///< the drive's other TPDOs off (bus load)

  std::uint32_t rpdo_cob_id(std::uint8_t node) const noexcept { return cob::rpdo(rpdo, node); }
  std::uint32_t tpdo_cob_id(std::uint8_t node) const noexcept { return cob::tpdo(tpdo, node); }
  std::uint16_t rpdo_communication() const noexcept { return pdo::rpdo_communication + rpdo - 1; }
  std::uint16_t rpdo_mapping() const noexcept { return pdo::rpdo_mapping + rpdo - 1; }
  std::uint16_t tpdo_communication() const noexcept { return pdo::tpdo_communication + tpdo - 1; }
  std::uint16_t tpdo_mapping() const noexcept { return pdo::tpdo_mapping + tpdo - 1; }

  /// Empty when usable, else what is wrong.
  std::string validation_error() const {
    if (rpdo < 1 || rpdo > 4) return "rpdo: expected 1..4, got " + std::to_string(rpdo);
    if (tpdo < 1 || tpdo > 4) return "tpdo: expected 1..4, got " + std::to_string(tpdo);
    if (rpdo_transmission > 240 && rpdo_transmission < 254)
      return "rpdo_transmission: expected 0..240, 254 or 255, got " + std::to_string(rpdo_transmission);
    // The controller judges every command on a TPDO answering a later SYNC.
    if (tpdo_transmission < 1 || tpdo_transmission > 240)
      return "tpdo_transmission: expected 1..240 (synchronous), got " + std::to_string(tpdo_transmission);
    return {};
  }
};

/// One expedited SDO transfer of a configuration: a download, or an upload whose answer must be
/// `value`.
struct PdoTransfer {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t size = 0;
  bool upload = false;  ///< read back: the answer must equal `value`
  std::uint32_t value = 0;
};

/// The transfers that configure one PDO and then read it back, in order.
using PdoSequence = std::array<PdoTransfer, 12>;

inline PdoSequence pdo_sequence(std::uint16_t communication, std::uint16_t mapping, std::uint32_t cob_id,
                                std::uint8_t transmission,
                                const std::array<std::uint32_t, 2>& entries) noexcept {
  return {{
      {communication, 1, 4, false, cob_id | pdo::not_valid},
      {mapping, 0, 1, false, 0},
      {mapping, 1, 4, false, entries[0]},
      {mapping, 2, 4, false, entries[1]},
      {mapping, 0, 1, false, 2},
      {communication, 2, 1, false, transmission},
      {communication, 1, 4, false, cob_id},
      {communication, 1, 4, true, cob_id},
      {communication, 2, 1, true, transmission},
      {mapping, 0, 1, true, 2},
      {mapping, 1, 4, true, entries[0]},
      {mapping, 2, 4, true, entries[1]},
  }};
}

/// The receive PDO of `layout` for `node`.
inline PdoSequence rpdo_sequence(const PdoLayout& layout, std::uint8_t node) noexcept {
  return pdo_sequence(layout.rpdo_communication(), layout.rpdo_mapping(), layout.rpdo_cob_id(node),
                      layout.rpdo_transmission, pdo::rpdo_entries);
}
inline PdoSequence tpdo_sequence(const PdoLayout& layout, std::uint8_t node) noexcept {
  return pdo_sequence(layout.tpdo_communication(), layout.tpdo_mapping(), layout.tpdo_cob_id(node),
                      layout.tpdo_transmission, pdo::tpdo_entries);
}
/// What a PDO object is, for messages: "RPDO1 communication", "TPDO2 mapping", or null.
inline const char* pdo_object_name(std::uint16_t index) noexcept {
  static constexpr const char* names[4][4] = {
      {"RPDO1 communication", "RPDO2 communication", "RPDO3 communication", "RPDO4 communication"},
      {"RPDO1 mapping", "RPDO2 mapping", "RPDO3 mapping", "RPDO4 mapping"},
      {"TPDO1 communication", "TPDO2 communication", "TPDO3 communication", "TPDO4 communication"},
      {"TPDO1 mapping", "TPDO2 mapping", "TPDO3 mapping", "TPDO4 mapping"},
  };
  const std::uint16_t bases[4] = {pdo::rpdo_communication, pdo::rpdo_mapping, pdo::tpdo_communication,
                                  pdo::tpdo_mapping};
  for (int k = 0; k < 4; ++k)
    if (index >= bases[k] && index < bases[k] + 4) return names[k][index - bases[k]];
  return nullptr;
}

}  // namespace serpentine::canopen
