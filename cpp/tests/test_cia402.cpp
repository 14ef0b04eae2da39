// The CiA 402 state machine: statusword decoding with the standard masks, controlword
// commands, the transition table, the bring-up sequence and the PDO1 codec.

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "serpentine/canopen/cia402.hpp"

using namespace serpentine::canopen;

TEST(Statusword, CanonicalWords) {
  EXPECT_EQ(decode_statusword(0x0000), DriveState::not_ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0040), DriveState::switch_on_disabled);
  EXPECT_EQ(decode_statusword(0x0021), DriveState::ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0023), DriveState::switched_on);
  EXPECT_EQ(decode_statusword(0x0027), DriveState::operation_enabled);
  EXPECT_EQ(decode_statusword(0x0007), DriveState::quick_stop_active);
  EXPECT_EQ(decode_statusword(0x000F), DriveState::fault_reaction_active);
  EXPECT_EQ(decode_statusword(0x0008), DriveState::fault);
}

TEST(Statusword, TypicalWordsOfRealDrives) {
  EXPECT_EQ(decode_statusword(0x0250), DriveState::switch_on_disabled);  // remote, voltage, bit 5 free
  EXPECT_EQ(decode_statusword(0x0231), DriveState::ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0233), DriveState::switched_on);
  EXPECT_EQ(decode_statusword(0x1637), DriveState::operation_enabled);  // + target reached, ack
  EXPECT_EQ(decode_statusword(0x0218), DriveState::fault);
  EXPECT_EQ(decode_statusword(0x0238), DriveState::fault);  // bit 5 is "don't care" in fault
}

TEST(Statusword, MasksNeverOverlapAndIgnoreTheOtherBits) {
  int unknown = 0;
  for (std::uint32_t word = 0; word <= 0xFFFF; ++word) {
    int matches = 0;
    for (const StatePattern& p : state_patterns)
      if ((word & p.mask) == p.value) ++matches;
    ASSERT_LE(matches, 1) << std::hex << word;
    const DriveState state = decode_statusword(static_cast<std::uint16_t>(word));
    if (matches == 0) {
      EXPECT_EQ(state, DriveState::unknown);
      ++unknown;
    }
    // Bits 4 and 7..15 never change the state.
    EXPECT_EQ(decode_statusword(static_cast<std::uint16_t>(word & 0x006F)), state);
  }
  EXPECT_GT(unknown, 0);  // e.g. 0x0001: ready to switch on without the quick stop bit
  EXPECT_EQ(decode_statusword(0x0001), DriveState::unknown);
}

TEST(Statusword, StateBitsRoundTrip) {
  const DriveState states[] = {DriveState::not_ready_to_switch_on, DriveState::switch_on_disabled,
                               DriveState::ready_to_switch_on,     DriveState::switched_on,
                               DriveState::operation_enabled,      DriveState::quick_stop_active,
                               DriveState::fault_reaction_active,  DriveState::fault};
  for (DriveState s : states) {
    EXPECT_EQ(decode_statusword(statusword_state_bits(s)), s) << drive_state_name(s);
    EXPECT_EQ(decode_statusword(statusword_state_bits(s) | 0xFF90), s) << drive_state_name(s);
  }
}

TEST(Statusword, ProfilePositionBits) {
  EXPECT_EQ(statusword::target_reached, 1u << 10);
  EXPECT_EQ(statusword::set_point_acknowledge, 1u << 12);
  EXPECT_EQ(statusword::following_error, 1u << 13);
  EXPECT_TRUE(target_reached(0x0427));
  EXPECT_FALSE(target_reached(0x0027));
  EXPECT_TRUE(set_point_acknowledged(0x1027));
  EXPECT_TRUE(following_error(0x2027));
  EXPECT_TRUE(internal_limit_active(0x0827));
}

TEST(Controlword, CommandValues) {
  EXPECT_EQ(controlword::shutdown, 0x06);
  EXPECT_EQ(controlword::switch_on, 0x07);
  EXPECT_EQ(controlword::enable_operation, 0x0F);
  EXPECT_EQ(controlword::disable_voltage, 0x00);
  EXPECT_EQ(controlword::quick_stop, 0x02);
  EXPECT_EQ(controlword::fault_reset, 0x80);
  EXPECT_EQ(controlword::halt, 1u << 8);
  EXPECT_EQ(controlword::new_set_point, 1u << 4);
  EXPECT_EQ(controlword::change_set_immediately, 1u << 5);
  EXPECT_EQ(controlword::relative, 1u << 6);
}

TEST(Controlword, DecodeAsTheDriveDoes) {
  EXPECT_EQ(decode_controlword(0x0000), DriveCommand::disable_voltage);
  EXPECT_EQ(decode_controlword(0x000D), DriveCommand::disable_voltage);  // bit 1 clear wins
  EXPECT_EQ(decode_controlword(0x0002), DriveCommand::quick_stop);
  EXPECT_EQ(decode_controlword(0x000B), DriveCommand::quick_stop);
  EXPECT_EQ(decode_controlword(0x0006), DriveCommand::shutdown);
  EXPECT_EQ(decode_controlword(0x000E), DriveCommand::shutdown);
  EXPECT_EQ(decode_controlword(0x0007), DriveCommand::switch_on);
  EXPECT_EQ(decode_controlword(0x000F), DriveCommand::enable_operation);
  // Operation-mode bits do not change the command.
  EXPECT_EQ(decode_controlword(0x001F), DriveCommand::enable_operation);
  EXPECT_EQ(decode_controlword(0x017F), DriveCommand::enable_operation);
  EXPECT_TRUE(fault_reset_edge(0x0000, 0x0080));
  EXPECT_FALSE(fault_reset_edge(0x0080, 0x0080));
  EXPECT_FALSE(fault_reset_edge(0x0080, 0x0000));
}

TEST(StateMachine, TransitionsOfCiA402) {
  using S = DriveState;
  using C = DriveCommand;
  struct Case {
    S from;
    C command;
    S to;
    int transition;
  };
  const Case cases[] = {
      {S::switch_on_disabled, C::shutdown, S::ready_to_switch_on, 2},
      {S::ready_to_switch_on, C::switch_on, S::switched_on, 3},
      {S::ready_to_switch_on, C::enable_operation, S::switched_on, 3},
      {S::switched_on, C::enable_operation, S::operation_enabled, 4},
      {S::operation_enabled, C::switch_on, S::switched_on, 5},
      {S::switched_on, C::shutdown, S::ready_to_switch_on, 6},
      {S::ready_to_switch_on, C::disable_voltage, S::switch_on_disabled, 7},
      {S::ready_to_switch_on, C::quick_stop, S::switch_on_disabled, 7},
      {S::operation_enabled, C::shutdown, S::ready_to_switch_on, 8},
      {S::operation_enabled, C::disable_voltage, S::switch_on_disabled, 9},
      {S::switched_on, C::disable_voltage, S::switch_on_disabled, 10},
      {S::switched_on, C::quick_stop, S::switch_on_disabled, 10},
      {S::operation_enabled, C::quick_stop, S::quick_stop_active, 11},
      {S::quick_stop_active, C::disable_voltage, S::switch_on_disabled, 12},
  };
  for (const Case& c : cases)
    EXPECT_EQ(next_state(c.from, c.command), c.to)
        << "transition " << c.transition << ": " << drive_state_name(c.from) << " + "
        << drive_command_name(c.command);
}

TEST(StateMachine, CommandsThatDoNotApplyLeaveTheState) {
  using S = DriveState;
  using C = DriveCommand;
  const C all[] = {C::disable_voltage, C::quick_stop, C::shutdown, C::switch_on, C::enable_operation};
  for (C c : all) {
    // Fault leaves only through the reset edge; the automatic states only by themselves.
    EXPECT_EQ(next_state(S::fault, c), S::fault);
    EXPECT_EQ(next_state(S::fault_reaction_active, c), S::fault_reaction_active);
    EXPECT_EQ(next_state(S::not_ready_to_switch_on, c), S::not_ready_to_switch_on);
    EXPECT_EQ(next_state(S::unknown, c), S::unknown);
  }
  EXPECT_EQ(next_state(S::switch_on_disabled, C::switch_on), S::switch_on_disabled);
  EXPECT_EQ(next_state(S::switch_on_disabled, C::enable_operation), S::switch_on_disabled);
  EXPECT_EQ(next_state(S::operation_enabled, C::enable_operation), S::operation_enabled);
  // Quick stop option code 2: no transition 16.
  EXPECT_EQ(next_state(S::quick_stop_active, C::enable_operation), S::quick_stop_active);
}

TEST(StateMachine, BringUpSequence) {
  // docs/design.md §9.3: 0x06 -> 0x07 -> 0x0F, checking the state after each.
  DriveState state = DriveState::switch_on_disabled;
  std::uint16_t previous = 0;
  const std::uint16_t expected[] = {0x06, 0x07, 0x0F};
  for (std::uint16_t word : expected) {
    const auto next = controlword_towards_operation_enabled(state, previous);
    ASSERT_TRUE(next.has_value());
    EXPECT_EQ(*next, word);
    state = next_state(state, decode_controlword(*next));
    previous = *next;
  }
  EXPECT_EQ(state, DriveState::operation_enabled);
  EXPECT_EQ(controlword_towards_operation_enabled(state, previous), std::optional<std::uint16_t>(0x0F));
}

TEST(StateMachine, FromFaultFirstZeroThenReset) {
  EXPECT_EQ(controlword_towards_operation_enabled(DriveState::fault, 0x0F),
            std::optional<std::uint16_t>(0x00));
  EXPECT_EQ(controlword_towards_operation_enabled(DriveState::fault, 0x00),
            std::optional<std::uint16_t>(0x80));
  EXPECT_EQ(controlword_towards_operation_enabled(DriveState::fault, 0x80),
            std::optional<std::uint16_t>(0x00));
  EXPECT_EQ(controlword_towards_operation_enabled(DriveState::quick_stop_active, 0x02),
            std::optional<std::uint16_t>(0x00));
  EXPECT_FALSE(controlword_towards_operation_enabled(DriveState::fault_reaction_active, 0).has_value());
  EXPECT_FALSE(controlword_towards_operation_enabled(DriveState::not_ready_to_switch_on, 0).has_value());
  EXPECT_FALSE(controlword_towards_operation_enabled(DriveState::unknown, 0).has_value());
}

TEST(StateMachine, NamesForLogs) {
  EXPECT_EQ(std::string(drive_state_name(DriveState::operation_enabled)), "operation enabled");
  EXPECT_EQ(std::string(drive_state_name(DriveState::switch_on_disabled)), "switch on disabled");
  EXPECT_EQ(std::string(drive_state_name(DriveState::fault_reaction_active)), "fault reaction active");
}

TEST(Pdo1, MappingBytes) {
  EXPECT_EQ(rpdo1_frame(5, 0x001F, 100000), make_frame(0x205, {0x1F, 0x00, 0xA0, 0x86, 0x01, 0x00}));
  EXPECT_EQ(tpdo1_frame(5, 0x1637, -1), make_frame(0x185, {0x37, 0x16, 0xFF, 0xFF, 0xFF, 0xFF}));

  DriveFeedback feedback;
  ASSERT_TRUE(decode_tpdo1(make_frame(0x193, {0x37, 0x16, 0xA0, 0x86, 0x01, 0x00}), feedback));
  EXPECT_EQ(feedback.node, 19);
  EXPECT_EQ(feedback.statusword, 0x1637);
  EXPECT_EQ(feedback.position_actual, 100000);
  EXPECT_EQ(feedback.state(), DriveState::operation_enabled);
  EXPECT_FALSE(decode_tpdo1(make_frame(0x193, {0x37, 0x16, 0xA0}), feedback));  // too short
  EXPECT_FALSE(decode_tpdo1(make_frame(0x213, {0x37, 0x16, 0xA0, 0x86, 0x01, 0x00}), feedback));

  DriveSetPoint set_point;
  ASSERT_TRUE(decode_rpdo1(rpdo1_frame(7, 0x000F, -42), set_point));
  EXPECT_EQ(set_point.node, 7);
  EXPECT_EQ(set_point.controlword, 0x000F);
  EXPECT_EQ(set_point.target_position, -42);
}
