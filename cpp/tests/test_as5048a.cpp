// The AS5048A daisy-chain codec (docs/design.md §12): byte-exact words, chain order, the decoder's
// rejections, and the whole path through the simulated chain.

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "heap_counter.hpp"
#include "serpentine/encoders/as5048a.hpp"
#include "serpentine/encoders/simulated_chain.hpp"

using serpentine::test::heap_allocations;

namespace enc = serpentine::encoders;
using serpentine::Angles;
using serpentine::Axis;

namespace {

constexpr double pi = 3.14159265358979323846;

/// A MISO window as a healthy chain would send it: `data[d]` answered by device d.
std::vector<std::uint8_t> miso_window(const std::vector<std::uint16_t>& data, bool error_flag = false) {
  std::vector<std::uint8_t> bytes(enc::chain_bytes(data.size()));
  for (std::size_t d = 0; d < data.size(); ++d)
    enc::put_chain_word(bytes.data(), data.size(), d, enc::response_word(data[d], error_flag));
  return bytes;
}

/// One sample as the host takes it: read angle twice, keep the second answer.
std::vector<std::uint8_t> read_sample(enc::SimulatedChain& chain) {
  std::vector<std::uint8_t> mosi(chain.window_bytes()), miso(chain.window_bytes());
  enc::write_chain_command(enc::command::read_angle, chain.devices(), mosi.data(), mosi.size());
  chain.transfer(mosi.data(), miso.data(), miso.size());
  chain.transfer(mosi.data(), miso.data(), miso.size());
  return miso;
}

}  // namespace

// --- words ------------------------------------------------------------------------------------

TEST(as5048aCodec, ParityMakesEveryWordEven) {
  EXPECT_TRUE(enc::odd_parity(0x3FFF | 0x4000));  // 15 ones: the parity bit must be set
  EXPECT_EQ(enc::with_parity(0x3FFF | 0x4000), 0xFFFF);
  EXPECT_FALSE(enc::odd_parity(0x4001));
  EXPECT_EQ(enc::with_parity(0x4001), 0x4001);
  EXPECT_EQ(enc::with_parity(0xFFFF & 0x7FFF), 0xFFFF);  // bit 15 of the input is recomputed
  EXPECT_EQ(enc::with_parity(0x8000), 0x0000);
  for (unsigned w = 0; w < 0x8000; w += 7) EXPECT_TRUE(enc::has_even_parity(enc::with_parity(w)));
}

TEST(as5048aCodec, CommandWordsAreExact) {
  EXPECT_EQ(enc::command::read_angle, 0xFFFF);
  EXPECT_EQ(enc::read_command(enc::address::angle), 0xFFFF);
  EXPECT_EQ(enc::command::clear_error_flag, 0x4001);
  EXPECT_EQ(enc::read_command(enc::address::clear_error_flag), 0x4001);
  EXPECT_EQ(enc::command::nop, 0x0000);
  EXPECT_EQ(enc::command::read_magnitude, 0x7FFE);
  // The diagnostics register lives at address 0x3FFD; reading it takes the read bit, and
  // 0x7FFD already has even parity. The bare 0x3FFD has 13 ones: a chip rejects it.
  EXPECT_EQ(enc::address::diagnostics_agc, 0x3FFD);
  EXPECT_EQ(enc::command::read_diagnostics, 0x7FFD);
  EXPECT_FALSE(enc::has_even_parity(0x3FFD));
}

TEST(as5048aCodec, WriteCommandAndDataFrame) {
  EXPECT_EQ(enc::write_command(enc::address::otp_zero_position_high), 0x8016);  // 3 ones -> parity
  EXPECT_EQ(enc::write_command(enc::address::programming_control), 0x0003);
  EXPECT_EQ(enc::data_frame(0x1234), 0x9234);
  EXPECT_EQ(enc::data_frame(0x0003), 0x0003);
  EXPECT_EQ(enc::data_frame(0xFFFF) & enc::read_bit, 0);  // bit 14 of a data frame is 0
}

TEST(as5048aCodec, ResponseWithAngle0x1234IsByteExact) {
  // 0x1234 has 5 ones, so the parity bit is set: 0x9234, sent as 0x92 then 0x34.
  EXPECT_EQ(enc::response_word(0x1234, false), 0x9234);
  std::array<std::uint8_t, 2> bytes{};
  enc::put_chain_word(bytes.data(), 1, 0, enc::response_word(0x1234, false));
  EXPECT_EQ(bytes[0], 0x92);
  EXPECT_EQ(bytes[1], 0x34);

  const enc::Response r = enc::decode_response(0x9234);
  EXPECT_TRUE(r.parity_ok);
  EXPECT_FALSE(r.error_flag);
  EXPECT_EQ(r.data, 0x1234);
  EXPECT_EQ(r.word, 0x9234);

  // With the error flag: 6 ones, parity bit clear.
  EXPECT_EQ(enc::response_word(0x1234, true), 0x5234);
  const enc::Response flagged = enc::decode_response(0x5234);
  EXPECT_TRUE(flagged.parity_ok);
  EXPECT_TRUE(flagged.error_flag);
  EXPECT_EQ(flagged.data, 0x1234);
}

TEST(as5048aCodec, EverySingleBitFlipBreaksParity) {
  for (int bit = 0; bit < 16; ++bit) {
    const auto corrupted = static_cast<std::uint16_t>(0x9234 ^ (1u << bit));
    EXPECT_FALSE(enc::decode_response(corrupted).parity_ok) << "bit " << bit;
  }
}

TEST(as5048aCodec, ErrorRegisterBits) {
  EXPECT_FALSE(enc::decode_error_register(0).any());
  const enc::ErrorRegister framing = enc::decode_error_register(0x0001);
  EXPECT_TRUE(framing.framing_error);
  EXPECT_FALSE(framing.command_invalid);
  EXPECT_FALSE(framing.parity_error);
  EXPECT_TRUE(enc::decode_error_register(0x0002).command_invalid);
  EXPECT_TRUE(enc::decode_error_register(0x0004).parity_error);
  const enc::ErrorRegister all = enc::decode_error_register(0x0007);
  EXPECT_TRUE(all.framing_error && all.command_invalid && all.parity_error);
}

TEST(as5048aCodec, DiagnosticsBits) {
  const enc::Diagnostics d = enc::decode_diagnostics(0x0180 | 0x2A);  // OCF, AGC 0xAA
  EXPECT_EQ(d.agc, 0xAA);
  EXPECT_TRUE(d.offset_compensation_finished);
  EXPECT_FALSE(d.cordic_overflow);
  EXPECT_FALSE(d.comp_low);
  EXPECT_FALSE(d.comp_high);
  EXPECT_TRUE(d.magnetic_field_ok());

  EXPECT_TRUE(enc::decode_diagnostics(1u << 9).cordic_overflow);
  EXPECT_TRUE(enc::decode_diagnostics(1u << 10).comp_low);
  EXPECT_TRUE(enc::decode_diagnostics(1u << 11).comp_high);
  EXPECT_FALSE(enc::decode_diagnostics(0x0000).magnetic_field_ok());  // start-up not finished
  EXPECT_FALSE(enc::decode_diagnostics(0x0100 | (1u << 11)).magnetic_field_ok());

  const enc::Diagnostics weak{250, true, false, false, true};
  EXPECT_EQ(enc::encode_diagnostics(weak), 0x09FA);
  const enc::Diagnostics back = enc::decode_diagnostics(enc::encode_diagnostics(weak));
  EXPECT_EQ(back.agc, 250);
  EXPECT_TRUE(back.comp_high);
  EXPECT_FALSE(back.comp_low);
}

// --- chain windows ----------------------------------------------------------------------------

TEST(as5048aCodec, FirstWordSentGoesToTheLastDevice) {
  const std::array<std::uint16_t, 3> commands{0x0011, 0x0022, 0x0033};  // by device
  std::array<std::uint8_t, 6> mosi{};
  EXPECT_EQ(enc::write_chain_commands(commands.data(), 3, mosi.data(), mosi.size()), 6u);
  const std::array<std::uint8_t, 6> expected{0x00, 0x33, 0x00, 0x22, 0x00, 0x11};
  EXPECT_EQ(mosi, expected);
  EXPECT_EQ(enc::chain_slot(2, 3), 0u);
  EXPECT_EQ(enc::chain_slot(0, 3), 2u);
}

TEST(as5048aCodec, FirstWordReceivedComesFromTheLastDevice) {
  const std::array<std::uint8_t, 6> miso{0x92, 0x34, 0x00, 0x03, 0x80, 0x01};
  std::array<std::uint16_t, 3> words{};
  ASSERT_TRUE(enc::read_chain_words(miso.data(), miso.size(), 3, words.data()));
  EXPECT_EQ(words[2], 0x9234);
  EXPECT_EQ(words[1], 0x0003);
  EXPECT_EQ(words[0], 0x8001);
  EXPECT_FALSE(enc::read_chain_words(miso.data(), 4, 3, words.data()));
}

TEST(as5048aCodec, SameCommandToEveryDeviceAndCapacityCheck) {
  std::vector<std::uint8_t> mosi(24, 0xAA);
  EXPECT_EQ(enc::write_chain_command(enc::command::read_angle, 12, mosi.data(), mosi.size()), 24u);
  for (std::uint8_t b : mosi) EXPECT_EQ(b, 0xFF);
  EXPECT_EQ(enc::write_chain_command(enc::command::clear_error_flag, 12, mosi.data(), 23), 0u);
  EXPECT_EQ(mosi[0], 0xFF);  // untouched when too small
  EXPECT_EQ(enc::chain_bytes(12), 24u);
}

// --- decoder ------------------------------------------------------------------------------------

TEST(as5048aChainDecoder, LayoutIsValidatedAtConstruction) {
  EXPECT_NO_THROW({ enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6)); });
  const auto message = [](const enc::ChainLayout& layout) {
    try {
      enc::ChainDecoder decoder(layout);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  enc::ChainLayout layout = enc::ChainLayout::interleaved(6);
  layout.channels.pop_back();
  EXPECT_NE(message(layout).find("expected 12 devices (2 per joint), got 11"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.channels[3].axis = Axis::yaw;  // joint 1 yaw twice, joint 1 pitch never
  EXPECT_NE(message(layout).find("joint 1 yaw is already measured by channels[2]"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.channels[5].direction = 0;
  EXPECT_NE(message(layout).find("channels[5].direction = 0: expected +1 or -1"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.channels[0].joint = 6;
  EXPECT_NE(message(layout).find("channels[0].joint = 6: expected 0..5"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.channels[1].zero_offset = 16384;
  EXPECT_NE(message(layout).find("zero_offset = 16384"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.channels[1].axis = Axis::bend;
  EXPECT_NE(message(layout).find("expected yaw or pitch"), std::string::npos);

  layout = enc::ChainLayout::interleaved(6);
  layout.max_jump = 0.0;
  EXPECT_NE(message(layout).find("max_jump"), std::string::npos);

  EXPECT_NE(message(enc::ChainLayout::interleaved(0)).find("joints = 0: expected >= 1"), std::string::npos);
}

TEST(as5048aChainDecoder, AppliesOffsetsDirectionAndWrapsToMinusPiPi) {
  enc::ChainLayout layout = enc::ChainLayout::interleaved(2);
  layout.channels[0] = {0, Axis::yaw, +1, 0};
  layout.channels[1] = {0, Axis::pitch, -1, 1000};
  layout.channels[2] = {1, Axis::yaw, +1, 16000};
  layout.channels[3] = {1, Axis::pitch, -1, 0};
  const enc::ChainDecoder decoder(layout);

  // 15336 is 2048 below the offset 1000 (mod 16384); 7808 is half a turn from 16000.
  const auto window = miso_window({4096, 15336, 7808, 8192});
  Angles angles = Angles::Zero(2, 2);
  const enc::ChainStatus s = decoder.decode(window.data(), window.size(), angles);
  ASSERT_TRUE(s.ok()) << enc::describe(s);
  EXPECT_EQ(angles(0, 0), pi / 2);  // whole counts convert exactly
  EXPECT_EQ(angles(0, 1), pi / 4);  // 2048 below the offset, direction -1
  EXPECT_EQ(angles(1, 0), pi);      // half a turn: +pi, never -pi
  EXPECT_EQ(angles(1, 1), pi);      // -(+pi) wraps to +pi as well
  for (int c = 0; c < 16384; c += 13) {
    const double a = enc::channel_angle({0, Axis::yaw, -1, 77}, static_cast<std::uint16_t>(c));
    EXPECT_GT(a, -pi);
    EXPECT_LE(a, pi);
  }
  EXPECT_EQ(enc::channel_angle({0, Axis::yaw, +1, 100}, 99), -enc::radians_per_count);
}

TEST(as5048aChainDecoder, MapsDevicesToJointsAndAxes) {
  // Wired from the tip: device 0 is joint 2's pitch, device 5 joint 0's yaw.
  enc::ChainLayout layout;
  layout.joints = 3;
  for (int d = 0; d < 6; ++d)
    layout.channels.push_back({2 - d / 2, d % 2 == 0 ? Axis::pitch : Axis::yaw, +1, 0});
  const enc::ChainDecoder decoder(layout);
  const auto window = miso_window({10, 11, 12, 13, 14, 15});
  Angles angles(3, 2);
  ASSERT_TRUE(decoder.decode(window.data(), window.size(), angles).ok());
  EXPECT_EQ(angles(2, 1), 10 * enc::radians_per_count);
  EXPECT_EQ(angles(2, 0), 11 * enc::radians_per_count);
  EXPECT_EQ(angles(1, 1), 12 * enc::radians_per_count);
  EXPECT_EQ(angles(1, 0), 13 * enc::radians_per_count);
  EXPECT_EQ(angles(0, 1), 14 * enc::radians_per_count);
  EXPECT_EQ(angles(0, 0), 15 * enc::radians_per_count);
}

TEST(as5048aChainDecoder, RejectsWrongLength) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  const auto window = miso_window(std::vector<std::uint16_t>(11, 100));
  Angles angles = Angles::Constant(6, 2, 7.0);
  const enc::ChainStatus s = decoder.decode(window.data(), window.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::wrong_length);
  EXPECT_EQ(s.expected, 24u);
  EXPECT_EQ(s.received, 22u);
  EXPECT_EQ(s.device, -1);
  EXPECT_EQ(enc::describe(s), "wrong length: expected 24 bytes, got 22");
  EXPECT_TRUE((angles.array() == 7.0).all());  // a rejected window writes nothing
}

TEST(as5048aChainDecoder, RejectsWrongShape) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  const auto window = miso_window(std::vector<std::uint16_t>(12, 100));
  Angles five(5, 2);
  enc::ChainStatus s = decoder.decode(window.data(), window.size(), five);
  EXPECT_EQ(s.fault, enc::ChainFault::wrong_shape);
  EXPECT_EQ(enc::describe(s), "wrong shape: expected 6 rows of angles, got 5");
  Angles six(6, 2);
  s = decoder.decode(window.data(), window.size(), five, six);
  EXPECT_EQ(s.fault, enc::ChainFault::wrong_shape);
  EXPECT_EQ(s.received, 5u);
}

TEST(as5048aChainDecoder, RejectsMisoStuckLowAndHigh) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  Angles angles(6, 2);
  const std::vector<std::uint8_t> low(24, 0x00), high(24, 0xFF);
  enc::ChainStatus s = decoder.decode(low.data(), low.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::miso_stuck_low);
  EXPECT_EQ(enc::describe(s), "MISO stuck low (all-zero chain)");
  // 0xFFFF is even parity with the error flag set; stuck-high is reported, not the flag.
  s = decoder.decode(high.data(), high.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::miso_stuck_high);
  EXPECT_EQ(enc::describe(s), "MISO stuck high (all-one chain)");
}

TEST(as5048aChainDecoder, RejectsBadParityNamingTheDevice) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  auto window = miso_window(std::vector<std::uint16_t>(12, 0x1234));
  const std::uint8_t* const device7 = window.data() + 2 * enc::chain_slot(7, 12);
  window[2 * enc::chain_slot(7, 12) + 1] ^= 0x01;  // device 7's word: 0x9234 -> 0x9235
  Angles angles = Angles::Constant(6, 2, 7.0);
  enc::ChainStatus s = decoder.decode(window.data(), window.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::bad_parity);
  EXPECT_EQ(s.device, 7);
  EXPECT_EQ(s.word, 0x9235);
  EXPECT_EQ(s.devices_at_fault, 1);
  EXPECT_EQ(device7[1], 0x35);
  EXPECT_EQ(enc::describe(s), "bad parity: device 7, word 0x9235 (1 device at fault)");
  EXPECT_TRUE((angles.array() == 7.0).all());

  window[2 * enc::chain_slot(2, 12)] ^= 0x80;  // and device 2's parity bit
  s = decoder.decode(window.data(), window.size(), angles);
  EXPECT_EQ(s.device, 2);  // first in chain order
  EXPECT_EQ(s.word, 0x1234);
  EXPECT_EQ(s.devices_at_fault, 2);
}

TEST(as5048aChainDecoder, RejectsErrorFlagNamingTheDevice) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  std::vector<std::uint16_t> data(12, 0x0400);
  auto window = miso_window(data);
  enc::put_chain_word(window.data(), 12, 4, enc::response_word(0x0400, true));
  Angles angles(6, 2);
  enc::ChainStatus s = decoder.decode(window.data(), window.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::error_flag);
  EXPECT_EQ(s.device, 4);
  EXPECT_EQ(s.word, 0x4400);
  EXPECT_EQ(enc::describe(s), "error flag raised: device 4, word 0x4400 (1 device at fault)");

  // A corrupted word elsewhere wins: its own flag bit cannot be trusted.
  window[2 * enc::chain_slot(9, 12) + 1] ^= 0x04;
  s = decoder.decode(window.data(), window.size(), angles);
  EXPECT_EQ(s.fault, enc::ChainFault::bad_parity);
  EXPECT_EQ(s.device, 9);
}

TEST(as5048aChainDecoder, RejectsImplausibleJump) {
  enc::ChainLayout layout = enc::ChainLayout::interleaved(6);
  layout.max_jump = enc::counts_to_radians(100);  // 100 counts per sample, about 2.2 deg
  const enc::ChainDecoder decoder(layout);
  std::vector<std::uint16_t> data(12, 500);
  Angles previous = Angles::Constant(6, 2, 500 * enc::radians_per_count);
  Angles angles = Angles::Constant(6, 2, 7.0);

  data[9] = 601;  // device 9 = joint 4 pitch, 101 counts away
  auto window = miso_window(data);
  enc::ChainStatus s = decoder.decode(window.data(), window.size(), previous, angles);
  EXPECT_EQ(s.fault, enc::ChainFault::implausible_jump);
  EXPECT_EQ(s.device, 9);
  EXPECT_EQ(s.joint, 4);
  EXPECT_EQ(s.axis, Axis::pitch);
  EXPECT_EQ(s.word, enc::response_word(601, false));
  EXPECT_DOUBLE_EQ(s.from, 500 * enc::radians_per_count);
  EXPECT_DOUBLE_EQ(s.to, 601 * enc::radians_per_count);
  EXPECT_DOUBLE_EQ(s.limit, 100 * enc::radians_per_count);
  EXPECT_EQ(s.devices_at_fault, 1);
  EXPECT_NE(enc::describe(s).find("implausible jump: device 9 (joint row 4 pitch)"), std::string::npos);
  EXPECT_TRUE((angles.array() == 7.0).all());

  data[9] = 600;  // exactly the limit is plausible
  window = miso_window(data);
  EXPECT_TRUE(decoder.decode(window.data(), window.size(), previous, angles).ok());

  // Without a previous sample there is nothing to compare with.
  data[9] = 9000;
  window = miso_window(data);
  EXPECT_TRUE(decoder.decode(window.data(), window.size(), angles).ok());
  // A NaN in the previous sample marks that angle as unknown.
  previous(4, 1) = std::nan("");
  EXPECT_TRUE(decoder.decode(window.data(), window.size(), previous, angles).ok());
}

TEST(as5048aChainDecoder, JumpIsMeasuredTheShortWayRound) {
  enc::ChainLayout layout = enc::ChainLayout::interleaved(1);
  layout.max_jump = enc::counts_to_radians(10);
  const enc::ChainDecoder decoder(layout);
  Angles angles(1, 2);
  // Yaw across +-pi: 8190 -> 8195 counts, i.e. just below +pi to just above -pi.
  auto window = miso_window({8190, 0});
  ASSERT_TRUE(decoder.decode(window.data(), window.size(), angles).ok());
  window = miso_window({8195, 0});
  // previous and output may be the same matrix: the usual "update in place" call.
  const enc::ChainStatus s = decoder.decode(window.data(), window.size(), angles, angles);
  ASSERT_TRUE(s.ok()) << enc::describe(s);
  EXPECT_LT(angles(0, 0), -pi + 0.01);
}

TEST(as5048aChainDecoder, DecodeAllocatesNothing) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  const auto good = miso_window(std::vector<std::uint16_t>(12, 321));
  auto bad = good;
  bad[5] ^= 1;
  Angles angles(6, 2), previous = Angles::Zero(6, 2);
  char text[200];
  const std::uint64_t before = heap_allocations.load();
  enc::ChainStatus s = decoder.decode(good.data(), good.size(), previous, angles);
  s = decoder.decode(bad.data(), bad.size(), angles);
  s = decoder.decode(bad.data(), 3, angles);
  enc::describe(s, text, sizeof text);
  EXPECT_EQ(heap_allocations.load(), before);
}

// --- through the simulated chain --------------------------------------------------------------

TEST(as5048aThroughSimulation, FirstReadAfterPowerUpAnswersTheNoCommand) {
  enc::SimulatedChain chain(12);
  for (std::size_t d = 0; d < 12; ++d) chain.set_angle(d, 1000.0 + 100.0 * d);
  std::vector<std::uint8_t> mosi(24), miso(24);
  enc::write_chain_command(enc::command::read_angle, 12, mosi.data(), mosi.size());

  // Window 1: every chip answers the "command" before power-up: data 0, no flag.
  chain.transfer(mosi.data(), miso.data(), miso.size());
  std::array<std::uint16_t, 12> words{};
  ASSERT_TRUE(enc::read_chain_words(miso.data(), miso.size(), 12, words.data()));
  for (std::uint16_t w : words) EXPECT_EQ(w, 0x0000);
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  Angles angles(6, 2);
  EXPECT_EQ(decoder.decode(miso.data(), miso.size(), angles).fault, enc::ChainFault::miso_stuck_low);

  // Window 2: the answers to window 1's read-angle commands.
  chain.transfer(mosi.data(), miso.data(), miso.size());
  ASSERT_TRUE(enc::read_chain_words(miso.data(), miso.size(), 12, words.data()));
  for (std::size_t d = 0; d < 12; ++d) EXPECT_EQ(words[d], enc::response_word(1000 + 100 * d, false));
}

TEST(as5048aThroughSimulation, TwelveDeviceChainEndToEnd) {
  // The prototype's chain with offsets, mixed directions and noise; recovered to 1 count.
  enc::ChainLayout layout = enc::ChainLayout::interleaved(6);
  for (std::size_t d = 0; d < 12; ++d) {
    layout.channels[d].zero_offset = static_cast<std::uint16_t>((1234 * (d + 1)) % 16384);
    layout.channels[d].direction = d % 3 == 0 ? -1 : +1;
  }
  layout.max_jump = enc::counts_to_radians(200);
  const enc::ChainDecoder decoder(layout);
  enc::SimulatedChain chain(12, 42);
  chain.set_noise(0.3);

  // Whole counts, inside the +-30 deg joint limits (1365 counts): with noise of 0.3 counts a
  // reading is then off by more than 1 count only past 5 sigma.
  Angles truth(6, 2);
  for (int j = 0; j < 6; ++j) {
    truth(j, 0) = enc::counts_to_radians(683 - 230 * j);
    truth(j, 1) = enc::counts_to_radians(-546 + 205 * j);
  }
  const auto place_magnets = [&](const Angles& angles) {
    for (std::size_t d = 0; d < 12; ++d) {
      const enc::EncoderChannel& c = layout.channels[d];
      const double counts =
          c.zero_offset + c.direction * enc::radians_to_counts(angles(c.joint, int(c.axis)));
      chain.set_angle(d, counts);
    }
  };
  const double one_count = enc::counts_to_radians(1.0) + 1e-12;  // rounding of the truth itself
  place_magnets(truth);
  Angles measured(6, 2);
  auto miso = read_sample(chain);
  enc::ChainStatus s = decoder.decode(miso.data(), miso.size(), measured);
  ASSERT_TRUE(s.ok()) << enc::describe(s);
  EXPECT_LE((measured - truth).cwiseAbs().maxCoeff(), one_count);

  // A second sample a little further on passes the jump check against the first.
  truth.array() += enc::counts_to_radians(26);
  place_magnets(truth);
  miso = read_sample(chain);
  s = decoder.decode(miso.data(), miso.size(), measured, measured);
  ASSERT_TRUE(s.ok()) << enc::describe(s);
  EXPECT_LE((measured - truth).cwiseAbs().maxCoeff(), one_count);
}

TEST(as5048aThroughSimulation, OrderInTheChain) {
  enc::SimulatedChain chain(12);
  chain.set_angle(11, 0x1234);  // the last device: its word arrives first
  chain.set_angle(0, 0x0ABC);   // the first device: its word arrives last
  chain.set_agc(3, 0x42);
  std::array<std::uint16_t, 12> commands;
  commands.fill(enc::command::read_angle);
  commands[3] = enc::command::read_diagnostics;
  std::vector<std::uint8_t> mosi(24), miso(24);
  enc::write_chain_commands(commands.data(), 12, mosi.data(), mosi.size());
  EXPECT_EQ(mosi[2 * 8], 0x7F);  // device 3 sits in slot 8 of 12
  EXPECT_EQ(mosi[2 * 8 + 1], 0xFD);
  chain.transfer(mosi.data(), miso.data(), miso.size());
  for (std::size_t d = 0; d < 12; ++d) EXPECT_EQ(chain.last_command(d), commands[d]) << "device " << d;
  chain.transfer(mosi.data(), miso.data(), miso.size());

  EXPECT_EQ(miso[0], 0x92);  // 0x1234 with its parity bit, byte-exact
  EXPECT_EQ(miso[1], 0x34);
  const enc::Response first = enc::decode_response(enc::chain_word(miso.data(), 12, 0));
  EXPECT_EQ(first.data, 0x0ABC);
  EXPECT_EQ(miso[22], first.word >> 8);
  const enc::Response diag = enc::decode_response(enc::chain_word(miso.data(), 12, 3));
  ASSERT_TRUE(diag.parity_ok);
  EXPECT_EQ(enc::decode_diagnostics(diag.data).agc, 0x42);
  EXPECT_TRUE(enc::decode_diagnostics(diag.data).magnetic_field_ok());
}

TEST(as5048aThroughSimulation, EveryInjectedFaultIsRejectedWithItsReason) {
  const enc::ChainDecoder decoder(enc::ChainLayout::interleaved(6));
  enc::SimulatedChain chain(12);
  for (std::size_t d = 0; d < 12; ++d) chain.set_angle(d, 100.0 * (d + 1));
  Angles angles(6, 2);
  const auto decode = [&](const std::vector<std::uint8_t>& miso) {
    return decoder.decode(miso.data(), miso.size(), angles);
  };
  ASSERT_TRUE(decode(read_sample(chain)).ok());

  chain.set_miso(enc::MisoLine::stuck_low);
  EXPECT_EQ(decode(read_sample(chain)).fault, enc::ChainFault::miso_stuck_low);
  chain.set_miso(enc::MisoLine::stuck_high);
  EXPECT_EQ(decode(read_sample(chain)).fault, enc::ChainFault::miso_stuck_high);
  chain.set_miso(enc::MisoLine::normal);
  ASSERT_TRUE(decode(read_sample(chain)).ok());

  // read_sample clocks two windows; the flip lands in the first, so flip after it.
  std::vector<std::uint8_t> mosi(24), miso(24);
  enc::write_chain_command(enc::command::read_angle, 12, mosi.data(), mosi.size());
  chain.transfer(mosi.data(), miso.data(), miso.size());
  chain.flip_bit_in_next_response(5, 3);
  chain.transfer(mosi.data(), miso.data(), miso.size());
  enc::ChainStatus s = decode(miso);
  EXPECT_EQ(s.fault, enc::ChainFault::bad_parity);
  EXPECT_EQ(s.device, 5);
  ASSERT_TRUE(decode(read_sample(chain)).ok());  // one-shot

  chain.raise_error_flag(8);
  s = decode(read_sample(chain));
  EXPECT_EQ(s.fault, enc::ChainFault::error_flag);
  EXPECT_EQ(s.device, 8);
  EXPECT_EQ(enc::decode_response(s.word).data, 900);  // the angle still comes with the flag

  // Recovery: the clear-error command, then its answer names the error, then reads are clean.
  enc::write_chain_command(enc::command::clear_error_flag, 12, mosi.data(), mosi.size());
  chain.transfer(mosi.data(), miso.data(), miso.size());
  enc::write_chain_command(enc::command::nop, 12, mosi.data(), mosi.size());
  chain.transfer(mosi.data(), miso.data(), miso.size());
  const enc::Response error = enc::decode_response(enc::chain_word(miso.data(), 12, 8));
  EXPECT_TRUE(enc::decode_error_register(error.data).command_invalid);
  ASSERT_TRUE(decode(read_sample(chain)).ok());

  // A short window: the host-side decoder refuses it; an odd byte count is a framing error.
  miso = read_sample(chain);
  s = decoder.decode(miso.data(), 23, angles);
  EXPECT_EQ(s.fault, enc::ChainFault::wrong_length);
  chain.transfer(mosi.data(), miso.data(), 23);
  for (std::size_t d = 0; d < 12; ++d) EXPECT_EQ(chain.error_register(d), enc::error_bits::framing_error);
  s = decode(read_sample(chain));
  EXPECT_EQ(s.fault, enc::ChainFault::error_flag);
  EXPECT_EQ(s.devices_at_fault, 12);
}

TEST(as5048aThroughSimulation, ImplausibleJumpFromAStepInTheMagnet) {
  enc::ChainLayout layout = enc::ChainLayout::interleaved(6);
  layout.max_jump = enc::counts_to_radians(50);
  const enc::ChainDecoder decoder(layout);
  enc::SimulatedChain chain(12);
  for (std::size_t d = 0; d < 12; ++d) chain.set_angle(d, 200.0);
  Angles angles(6, 2);
  auto miso = read_sample(chain);
  ASSERT_TRUE(decoder.decode(miso.data(), miso.size(), angles).ok());
  chain.set_angle(6, 400.0);  // joint 3 yaw
  miso = read_sample(chain);
  const enc::ChainStatus s = decoder.decode(miso.data(), miso.size(), angles, angles);
  EXPECT_EQ(s.fault, enc::ChainFault::implausible_jump);
  EXPECT_EQ(s.device, 6);
  EXPECT_EQ(s.joint, 3);
  EXPECT_EQ(s.axis, Axis::yaw);
  EXPECT_DOUBLE_EQ(s.to - s.from, enc::counts_to_radians(200));
  EXPECT_DOUBLE_EQ(angles(3, 0), enc::counts_to_radians(200));  // last good sample kept
}

TEST(as5048aThroughSimulation, TransferAllocatesNothing) {
  enc::SimulatedChain chain(12, 7);
  chain.set_noise(1.0);
  std::vector<std::uint8_t> mosi(26, 0xFF), miso(26);
  const std::uint64_t before = heap_allocations.load();
  chain.transfer(mosi.data(), miso.data(), 24);
  chain.transfer(mosi.data(), miso.data(), 23);
  chain.transfer(mosi.data(), miso.data(), 26);
  chain.transfer(mosi.data(), nullptr, 24);
  EXPECT_EQ(heap_allocations.load(), before);
}
