#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

std::string_view describe(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kUnknownId:
      return "unknown CAN id";
    case DecodeError::kWrongLength:
      return "wrong data length";
    case DecodeError::kNotClassicDataFrame:
      return "not a classic 11-bit data frame";
    case DecodeError::kValueOutOfRange:
      return "value out of range";
    case DecodeError::kUnknownStatus:
      return "unknown status code";
    case DecodeError::kRepeatedSequence:
      return "repeated sequence number";
    case DecodeError::kStaleSequence:
      return "stale sequence number";
  }
  return "unknown decode error";
}

}  // namespace swarm::drivers
