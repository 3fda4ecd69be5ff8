// Names of the swarm's DDS topics (DESIGN.md, "Messages").
#pragma once

#include <string_view>

namespace swarm::transport {

inline constexpr std::string_view kRulesTopic = "swarm/rules";
inline constexpr std::string_view kLeaderTopic = "swarm/leader";
inline constexpr std::string_view kStateTopic = "swarm/state";

}  // namespace swarm::transport
