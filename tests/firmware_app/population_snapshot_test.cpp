// The snapshot the control thread fills: it serializes to the learner's own
// bytes, and capturing allocates nothing.
#include "swarm/firmware_app/population_snapshot.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "allocation_counter.hpp"
#include "navigation_population.hpp"
#include "swarm/core/population_codec.hpp"

namespace swarm::firmware_app {
namespace {

using test_support::grown_learner;
using test_support::navigation_parameters;
using test_support::NavigationLearner;
using Snapshot = PopulationSnapshot<NavigationLearner>;

std::size_t live_classifiers(const NavigationLearner& learner) {
  std::size_t n = 0;
  learner.for_each_classifier([&](std::uint32_t, const auto&) { ++n; });
  return n;
}

// Grown, then pushed over N with hand-made classifiers and cut back by
// deletion, so that deleted, not yet compacted slots sit among live ones.
std::unique_ptr<NavigationLearner> learner_with_deleted_slots() {
  auto learner = grown_learner(11, 3000);
  for (std::uint64_t i = 0; i < 200; ++i) {
    NavigationLearner::Init init;
    init.condition.value[0] = i;
    init.condition.care[0] = (std::uint64_t{1} << core::kNavigationConditionBits) - 1;
    init.action = static_cast<int>(i % core::kMotionPrimitives);
    init.time_stamp = learner->time();
    learner->add_classifier(init);
  }
  learner->delete_from_population();
  return learner;
}

TEST(PopulationSnapshot, SerializesToTheLearnersBytes) {
  const auto learner = learner_with_deleted_slots();
  // The case that matters: slots with numerosity 0 must be skipped.
  ASSERT_GT(learner->slot_count(), live_classifiers(*learner));
  auto snapshot = std::make_unique<Snapshot>();
  snapshot->capture(*learner);
  EXPECT_EQ(snapshot->size(), live_classifiers(*learner));
  EXPECT_EQ(snapshot->time(), learner->time());
  const std::vector<std::uint8_t> from_learner = core::save_population(*learner);
  EXPECT_EQ(core::save_population(*snapshot), from_learner);

  // And the bytes load back into a learner of the robot's type.
  auto loaded = std::make_unique<NavigationLearner>(navigation_parameters(1));
  const auto load = core::load_population(*loaded, core::save_population(*snapshot));
  ASSERT_TRUE(load) << load.error;
  EXPECT_EQ(load.macro_classifiers, snapshot->size());
  EXPECT_EQ(core::save_population(*loaded), from_learner);
}

TEST(PopulationSnapshot, RecaptureReplacesTheWholeContent) {
  auto snapshot = std::make_unique<Snapshot>();
  snapshot->capture(*grown_learner(3, 3000));
  const auto smaller = grown_learner(4, 150);
  ASSERT_LT(live_classifiers(*smaller), snapshot->size());
  snapshot->capture(*smaller);
  EXPECT_EQ(core::save_population(*snapshot), core::save_population(*smaller));

  const auto empty = std::make_unique<NavigationLearner>(navigation_parameters(5));
  snapshot->capture(*empty);
  EXPECT_TRUE(snapshot->empty());
  EXPECT_EQ(core::save_population(*snapshot), core::save_population(*empty));
}

TEST(PopulationSnapshot, CaptureAllocatesNothing) {
  const auto learner = learner_with_deleted_slots();
  const auto other = grown_learner(12, 500);
  auto snapshot = std::make_unique<Snapshot>();
  const long before = swarm::testing::heap_operations();
  snapshot->capture(*learner);
  snapshot->capture(*other);
  snapshot->capture(*learner);
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after - before, 0);
  // The counter counts: serializing allocates the byte buffer.
  EXPECT_FALSE(core::save_population(*snapshot).empty());
  EXPECT_GT(swarm::testing::heap_operations(), after);
  EXPECT_EQ(snapshot->size(), live_classifiers(*learner));
}

}  // namespace
}  // namespace swarm::firmware_app
