#include "swarm/drivers/range_frame.hpp"

#include <gtest/gtest.h>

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
  frame.can_id = 0x110;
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
  frame.data[2] = 9;
  const auto bad_status = decode_range(frame);
  EXPECT_EQ(bad_status.error, DecodeError::kUnknownStatus);
  EXPECT_FALSE(bad_status);
  EXPECT_EQ(bad_status.reading, RangeReading{});  // no partial result leaks out
  EXPECT_EQ(describe(DecodeError::kUnknownStatus), "unknown status code");
}

}  // namespace
}  // namespace swarm::drivers
