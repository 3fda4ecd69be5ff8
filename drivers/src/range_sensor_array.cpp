#include "swarm/drivers/range_sensor_array.hpp"

#include <algorithm>

namespace swarm::drivers {
namespace {

constexpr double kMaxRangeFrameMetres = kMaxRangeMm / 1000.0;

// now_ns - received_ns, without overflow for any pair of times. A clock that
// went backwards (a restarted simulation) gives age 0, not a negative age.
std::int64_t age_since(std::int64_t received_ns, std::int64_t now_ns) noexcept {
  // A clock that went back before the receipt (a restarted simulation, a
  // reset clock) makes the reading as old as can be: stale, not fresh.
  if (now_ns < received_ns)
    return kNeverReceivedAgeNs - 1;
  if (now_ns == received_ns)
    return 0;
  // Modular unsigned difference: exact, since now_ns > received_ns.
  const std::uint64_t age =
      static_cast<std::uint64_t>(now_ns) - static_cast<std::uint64_t>(received_ns);
  return age >= static_cast<std::uint64_t>(kNeverReceivedAgeNs) ? kNeverReceivedAgeNs - 1
                                                                : static_cast<std::int64_t>(age);
}

}  // namespace

std::optional<std::string> RangeSensorArrayConfig::validate() const {
  if (sensor_count < 1 || sensor_count > kMaxRangeSensors)
    return "sensor_count must be in [1, " + std::to_string(kMaxRangeSensors) + "], got " +
           std::to_string(sensor_count);
  if (!(max_range_m > 0.0 && max_range_m <= kMaxRangeFrameMetres))
    return "max_range_m must be in (0, " + std::to_string(kMaxRangeFrameMetres) + "] m";
  if (range_stale_timeout_ns <= 0)
    return std::string("range_stale_timeout_ns must be positive");
  if (pose_stale_timeout_ns <= 0)
    return std::string("pose_stale_timeout_ns must be positive");
  return std::nullopt;
}

RangeSensorArray::RangeSensorArray(const RangeSensorArrayConfig& config) noexcept
    : config_(config) {
  config_.sensor_count =
      std::clamp(config_.sensor_count, static_cast<std::uint8_t>(1), kMaxRangeSensors);
}

DecodeError RangeSensorArray::accept(const can_frame& frame, std::int64_t now_ns) noexcept {
  // Extended and error frames belong to other protocols on the bus.
  if ((frame.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) != 0) {
    ++not_ours_;
    return DecodeError::kNotClassicDataFrame;
  }
  const canid_t id = frame.can_id & CAN_SFF_MASK;
  if (id >= kRangeFrameBaseId && id < kRangeFrameBaseId + kMaxRangeSensors)
    return accept_range(frame, now_ns);
  if (id == kPoseFrameId)
    return accept_pose(frame, now_ns);
  ++not_ours_;
  return DecodeError::kUnknownId;
}

DecodeError RangeSensorArray::accept_range(const can_frame& frame, std::int64_t now_ns) noexcept {
  const auto decoded = decode_range(frame);
  if (!decoded) {
    counters_.count(decoded.error);
    return decoded.error;
  }
  const RangeReading& reading = decoded.reading;
  if (reading.sensor >= config_.sensor_count) {
    counters_.count(DecodeError::kUnknownId);
    return DecodeError::kUnknownId;
  }
  SensorState& sensor = sensors_[reading.sensor];
  const DecodeError sequence = sensor.sequence.check(reading.sequence);
  counters_.count(sequence);
  if (sequence != DecodeError::kNone)
    return sequence;
  sensor.distance_mm = reading.distance_mm;
  sensor.status = reading.status;
  sensor.received = true;
  sensor.received_ns = now_ns;
  return DecodeError::kNone;
}

DecodeError RangeSensorArray::accept_pose(const can_frame& frame, std::int64_t now_ns) noexcept {
  const auto decoded = decode_pose(frame);
  counters_.count(decoded.error);
  if (!decoded)
    return decoded.error;
  pose_ = decoded.pose;
  pose_received_ = true;
  pose_received_ns_ = now_ns;
  return DecodeError::kNone;
}

RangeHealth RangeSensorArray::sensor_health(const SensorState& sensor,
                                            std::int64_t now_ns) const noexcept {
  if (!sensor.received)
    return RangeHealth::kMissing;
  // A stale reading says nothing about now, whatever its status was.
  if (age_since(sensor.received_ns, now_ns) > config_.range_stale_timeout_ns)
    return RangeHealth::kStale;
  if (sensor.status == RangeStatus::kSensorFault)
    return RangeHealth::kError;
  return RangeHealth::kOk;
}

double RangeSensorArray::sensor_distance_m(const SensorState& sensor) const noexcept {
  if (!sensor.received || sensor.status != RangeStatus::kOk)
    return config_.max_range_m;
  return std::min(static_cast<double>(sensor.distance_mm) / 1000.0, config_.max_range_m);
}

void RangeSensorArray::snapshot(std::int64_t now_ns, RangeScan& scan, Pose& pose) const noexcept {
  scan.sensor_count = config_.sensor_count;
  for (std::uint8_t k = 0; k < kMaxRangeSensors; ++k) {
    const SensorState& sensor = sensors_[k];
    if (k >= config_.sensor_count) {
      scan.distance_m[k] = config_.max_range_m;
      scan.health[k] = RangeHealth::kMissing;
      scan.age_ns[k] = kNeverReceivedAgeNs;
      continue;
    }
    scan.distance_m[k] = sensor_distance_m(sensor);
    scan.health[k] = sensor_health(sensor, now_ns);
    scan.age_ns[k] = sensor.received ? age_since(sensor.received_ns, now_ns) : kNeverReceivedAgeNs;
  }
  pose.x_m = pose_.x_m;
  pose.y_m = pose_.y_m;
  pose.heading_rad = pose_.heading_rad;
  pose.age_ns = pose_received_ ? age_since(pose_received_ns_, now_ns) : kNeverReceivedAgeNs;
  pose.valid = pose_received_ && pose.age_ns <= config_.pose_stale_timeout_ns;
}

bool RangeSensorArray::healthy(std::int64_t now_ns) const noexcept {
  for (std::uint8_t k = 0; k < config_.sensor_count; ++k) {
    if (sensor_health(sensors_[k], now_ns) != RangeHealth::kOk)
      return false;
  }
  return pose_received_ && age_since(pose_received_ns_, now_ns) <= config_.pose_stale_timeout_ns;
}

}  // namespace swarm::drivers
