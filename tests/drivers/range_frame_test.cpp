#include "swarm/drivers/range_frame.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace swarm::drivers {
namespace {

TEST(RangeFrame, RoundTripsEveryField) {
  const RangeReading reading{7, 1234, RangeStatus::kNoEcho, 200};
  const can_frame frame = encode_range(reading);
  EXPECT_EQ(frame.can_id, 0x107U);
  EXPECT_EQ(frame.can_dlc, 4);
  EXPECT_EQ(frame.data[0], 0xd2);  // 1234 = 0x04d2, little-endian
  EXPECT_EQ(frame.data[1], 0x04);
  const auto decoded = decode_range(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_EQ(decoded.reading, reading);
}

TEST(RangeFrame, CoversThirtyTwoSensors) {
  EXPECT_EQ(kMaxRangeSensors, 32);
  for (std::uint8_t sensor = 0; sensor < kMaxRangeSensors; ++sensor) {
    const RangeReading reading{sensor, static_cast<std::uint16_t>(100U * sensor), RangeStatus::kOk,
                               static_cast<std::uint8_t>(255U - sensor)};
    const can_frame frame = encode_range(reading);
    EXPECT_EQ(frame.can_id, 0x100U + sensor);
    const auto decoded = decode_range(frame);
    ASSERT_TRUE(decoded) << "sensor " << int{sensor} << ": " << describe(decoded.error);
    EXPECT_EQ(decoded.reading, reading);
  }
  EXPECT_EQ(encode_range({31, 0, RangeStatus::kOk, 0}).can_id, 0x11FU);
}

TEST(RangeFrame, RoundTripsExtremeValues) {
  for (const RangeReading reading :
       {RangeReading{0, 0, RangeStatus::kOk, 0},
        RangeReading{31, kMaxRangeMm, RangeStatus::kSensorFault, 255}}) {
    const can_frame frame = encode_range(reading);
    const auto decoded = decode_range(frame);
    ASSERT_TRUE(decoded) << describe(decoded.error);
    EXPECT_EQ(decoded.reading, reading);
  }
  const can_frame frame = encode_range({0, kMaxRangeMm, RangeStatus::kOk, 0xab});
  EXPECT_EQ(frame.data[0], 0x60);  // 60000 = 0xea60
  EXPECT_EQ(frame.data[1], 0xea);
  EXPECT_EQ(frame.data[2], 0);
  EXPECT_EQ(frame.data[3], 0xab);
}

TEST(RangeFrame, EncodeClampsInsteadOfWrapping) {
  const can_frame frame = encode_range({40, 65535, RangeStatus::kOk, 0});
  const auto decoded = decode_range(frame);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded.reading.sensor, kMaxRangeSensors - 1);
  EXPECT_EQ(decoded.reading.distance_mm, kMaxRangeMm);
}

TEST(RangeFrame, RejectsMalformedFrames) {
  const can_frame good = encode_range({2, 500, RangeStatus::kOk, 1});
  can_frame frame = good;
  frame.can_dlc = 3;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kWrongLength);
  frame.can_dlc = 8;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kWrongLength);
  frame = good;
  frame.can_id = 0x120;  // one past sensor 31
  EXPECT_EQ(decode_range(frame).error, DecodeError::kUnknownId);
  frame.can_id = 0x0ff;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kUnknownId);
  frame = good;
  frame.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kNotClassicDataFrame);
  frame = good;
  frame.can_id |= 0x06000000U;  // bits above the 11-bit id without CAN_EFF_FLAG (found by fuzzing)
  EXPECT_EQ(decode_range(frame).error, DecodeError::kNotClassicDataFrame);
  frame = good;
  frame.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kNotClassicDataFrame);
  frame = good;
  frame.data[0] = 0xff;
  frame.data[1] = 0xff;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.data[0] = 0x61;  // 60001: one above the range
  frame.data[1] = 0xea;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.can_id |= CAN_ERR_FLAG;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kNotClassicDataFrame);
  frame = good;
  frame.can_dlc = 0;
  EXPECT_EQ(decode_range(frame).error, DecodeError::kWrongLength);
  frame = good;
  frame.data[2] = 3;  // first unknown status
  EXPECT_EQ(decode_range(frame).error, DecodeError::kUnknownStatus);
  frame = good;
  frame.data[2] = 9;
  const auto bad_status = decode_range(frame);
  EXPECT_EQ(bad_status.error, DecodeError::kUnknownStatus);
  EXPECT_FALSE(bad_status);
  EXPECT_EQ(bad_status.reading, RangeReading{});  // no partial result leaks out
  EXPECT_EQ(describe(DecodeError::kUnknownStatus), "unknown status code");
}

}  // namespace
}  // namespace swarm::drivers
