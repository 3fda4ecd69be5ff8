// The range-sensor-array driver: a thin shell over the range and pose codecs
// that assembles received frames into one fixed-size RangeScan and Pose for
// the control loop. No port inside: the caller reads frames from its CanPort
// and hands each one to accept(). Allocates nothing after construction.
//
// `now_ns` is whatever monotonic clock the caller runs on (a robot:
// CLOCK_MONOTONIC; HIL lock-step: simulated time), the same clock for
// accept(), snapshot() and healthy(). Take it when the frame is read, not
// from ReceivedFrame::timestamp_ns (that one is CLOCK_REALTIME).
#pragma once

#include <linux/can.h>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "swarm/drivers/decode_error.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/sequence_check.hpp"

namespace swarm::drivers {

// The age of something never received.
inline constexpr std::int64_t kNeverReceivedAgeNs = std::numeric_limits<std::int64_t>::max();

struct RangeSensorArrayConfig {
  std::uint8_t sensor_count = 24;  // sensors 0..count-1 (ids 0x100..), 1..kMaxRangeSensors
  double max_range_m = 5.0;        // reported for "no echo"; longer readings are cut to it
  std::int64_t range_stale_timeout_ns = 200'000'000;  // a reading older than this is kStale
  std::int64_t pose_stale_timeout_ns = 200'000'000;   // a pose older than this is not valid

  // nullopt if usable, else a message naming the bad field.
  [[nodiscard]] std::optional<std::string> validate() const;
};

enum class RangeHealth : std::uint8_t {
  kOk = 0,
  kStale,    // the last reading is older than range_stale_timeout_ns
  kMissing,  // no reading received yet
  kError,    // the last reading reported a sensor fault
};

// One scan of the array. Entries at and beyond sensor_count are kMissing.
struct RangeScan {
  std::uint8_t sensor_count = 0;
  // Metres, 0..max_range_m. No echo -> max_range_m. kStale keeps the last
  // reading; kMissing and kError give max_range_m: check `health`.
  std::array<double, kMaxRangeSensors> distance_m{};
  std::array<RangeHealth, kMaxRangeSensors> health{};
  // now_ns minus the receive time of the last accepted reading (0 if the clock
  // went backwards); kNeverReceivedAgeNs if none.
  std::array<std::int64_t, kMaxRangeSensors> age_ns{};
};

struct Pose {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  std::int64_t age_ns = kNeverReceivedAgeNs;  // as RangeScan::age_ns
  bool valid = false;                         // received, and no older than pose_stale_timeout_ns
};

class RangeSensorArray {
 public:
  // Precondition: config.validate() is nullopt (a bad sensor_count is cut to
  // 1..kMaxRangeSensors so that nothing is indexed out of bounds).
  explicit RangeSensorArray(const RangeSensorArrayConfig& config) noexcept;

  // Takes one received frame. Range frames of configured sensors and pose
  // frames are decoded and sequence-checked (range only); every outcome of
  // those is counted in counters(). A range id beyond sensor_count gives
  // kUnknownId, counted there too (a configuration mismatch). Any other frame
  // (another id, extended or error frame) is someone else's on a shared bus:
  // kUnknownId or kNotClassicDataFrame, counted only in not_ours(). A rejected
  // frame changes no reading.
  DecodeError accept(const can_frame& frame, std::int64_t now_ns) noexcept;

  // Fills `scan` and `pose` as of now_ns. Never allocates.
  void snapshot(std::int64_t now_ns, RangeScan& scan, Pose& pose) const noexcept;

  // True when every configured sensor is kOk and the pose is valid.
  [[nodiscard]] bool healthy(std::int64_t now_ns) const noexcept;

  [[nodiscard]] const RangeSensorArrayConfig& config() const noexcept { return config_; }
  // Outcomes of our frames: accepted (kNone) and every rejection kind.
  [[nodiscard]] const DecodeCounters& counters() const noexcept { return counters_; }
  // Frames on the bus that are not for this driver.
  [[nodiscard]] std::uint64_t not_ours() const noexcept { return not_ours_; }
  // Sequence statistics of one sensor (missed frames, resyncs, ...).
  // Precondition: sensor < kMaxRangeSensors.
  [[nodiscard]] const SequenceCounters& sequence_counters(std::uint8_t sensor) const noexcept {
    return sensors_[sensor].sequence.counters();
  }

 private:
  struct SensorState {
    SequenceCheck<std::uint8_t> sequence;
    std::uint16_t distance_mm = 0;
    RangeStatus status = RangeStatus::kOk;
    bool received = false;
    std::int64_t received_ns = 0;
  };

  DecodeError accept_range(const can_frame& frame, std::int64_t now_ns) noexcept;
  DecodeError accept_pose(const can_frame& frame, std::int64_t now_ns) noexcept;
  [[nodiscard]] RangeHealth sensor_health(const SensorState& sensor,
                                          std::int64_t now_ns) const noexcept;
  [[nodiscard]] double sensor_distance_m(const SensorState& sensor) const noexcept;

  RangeSensorArrayConfig config_;
  std::array<SensorState, kMaxRangeSensors> sensors_{};
  PoseReading pose_{};
  bool pose_received_ = false;
  std::int64_t pose_received_ns_ = 0;
  DecodeCounters counters_{};
  std::uint64_t not_ours_ = 0;
};

}  // namespace swarm::drivers
