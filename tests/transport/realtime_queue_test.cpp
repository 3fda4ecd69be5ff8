#include "swarm/transport/realtime_queue.hpp"

#include <gtest/gtest.h>

namespace swarm::transport {
namespace {

TEST(RealtimeQueue, AFullQueueDropsCountsAndKeepsWhatItHolds) {
  RealtimeQueue<int> queue(4);
  for (int i = 0; i < 6; ++i)
    (void)queue.try_push(i);
  EXPECT_EQ(queue.size(), 4U);
  EXPECT_EQ(queue.dropped(), 2U);
  int item = -1;
  for (int want = 0; want < 4; ++want) {
    ASSERT_TRUE(queue.try_pop(item));
    EXPECT_EQ(item, want);  // the first four, in order; the newest two dropped
  }
  EXPECT_FALSE(queue.try_pop(item));
}

TEST(RealtimeQueue, ThePeakIsTheDeepestItWasNotItsDepthNow) {
  RealtimeQueue<int> queue(8);
  EXPECT_EQ(queue.peak(), 0U);
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(queue.try_push(i));
  int item = 0;
  while (queue.try_pop(item)) {
  }
  ASSERT_TRUE(queue.try_push(9));
  EXPECT_EQ(queue.size(), 1U);
  EXPECT_EQ(queue.peak(), 3U);
  for (int i = 0; i < 20; ++i)
    (void)queue.try_push(i);
  EXPECT_EQ(queue.peak(), 8U);  // never above the capacity
}

}  // namespace
}  // namespace swarm::transport
