// Picking a frame's decoder by its 11-bit id (frame_id.hpp).
#include "swarm/drivers/frame_id.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::drivers {
namespace {

constexpr can_frame frame_with_id(canid_t can_id) {
  can_frame frame{};
  frame.can_id = can_id;
  return frame;
}

TEST(FrameId, ADataFrameHasItsIdAndNoOther) {
  const can_frame sync = frame_with_id(kSyncFrameId);
  EXPECT_TRUE(has_standard_id(sync, kSyncFrameId));
  EXPECT_TRUE(is_standard_data_frame(sync, kSyncFrameId));
  EXPECT_FALSE(has_standard_id(sync, kPoseFrameId));
  EXPECT_FALSE(is_standard_data_frame(sync, kPoseFrameId));
  EXPECT_TRUE(has_standard_id(frame_with_id(0x7FF), 0x7FF));
  EXPECT_TRUE(has_standard_id(frame_with_id(0x000), 0x000));
}

TEST(FrameId, AnExtendedFrameHasNoStandardId) {
  // Its low 11 bits are the motor id, but it is another protocol's frame.
  const can_frame extended = frame_with_id(CAN_EFF_FLAG | 0x1000U | kMotorFrameId);
  EXPECT_FALSE(has_standard_id(extended, kMotorFrameId));
  EXPECT_FALSE(is_standard_data_frame(extended, kMotorFrameId));
  EXPECT_FALSE(has_standard_id(frame_with_id(CAN_EFF_FLAG | kMotorFrameId), kMotorFrameId));
}

TEST(FrameId, RemoteAndErrorFramesHaveTheIdButAreNoDataFrames) {
  const can_frame remote = frame_with_id(CAN_RTR_FLAG | kSyncFrameId);
  EXPECT_TRUE(has_standard_id(remote, kSyncFrameId));  // the decoder rejects it and says why
  EXPECT_FALSE(is_standard_data_frame(remote, kSyncFrameId));
  // An error frame's class bits can look like an id (CAN_ERR_BUSERROR is 0x080).
  const can_frame error = frame_with_id(CAN_ERR_FLAG | CAN_ERR_BUSERROR);
  EXPECT_TRUE(has_standard_id(error, kSyncFrameId));
  EXPECT_FALSE(is_standard_data_frame(error, kSyncFrameId));
}

TEST(FrameId, WorksAtCompileTime) {
  static_assert(has_standard_id(frame_with_id(kMotorFrameId), kMotorFrameId));
  static_assert(
      !is_standard_data_frame(frame_with_id(CAN_RTR_FLAG | kMotorFrameId), kMotorFrameId));
}

}  // namespace
}  // namespace swarm::drivers
