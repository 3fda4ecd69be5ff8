// What the onboard program says about its control loop at exit: a summary
// for the console and the same figures as JSON (firmware_app --stats FILE),
// from the loop's counters and histograms. Main thread only (allocates).
#pragma once

#include <string>

#include "swarm/firmware_app/control_loop.hpp"
#include "swarm/firmware_app/loop_timing.hpp"

namespace swarm::firmware_app {

struct RunFacts {
  double run_seconds = 0.0;  // wall-clock time the loop ran
  double startup_to_first_step_s = 0.0;
  std::size_t population_loaded = 0;  // macroclassifiers loaded at start
  std::size_t map_cells_loaded = 0;   // obstacle cells of the map loaded at start
  std::uint64_t saves = 0;
  std::uint64_t save_failures = 0;
  std::uint64_t skipped_saves = 0;  // the loop did not answer a snapshot request in time
  RealtimeOutcome realtime;
  // The swarm over DDS (from the node's counters at exit; zero without DDS).
  bool dds = false;
  std::uint64_t dds_rules_written = 0;
  std::uint64_t dds_rules_received = 0;
  std::uint64_t dds_rules_rejected = 0;
  std::uint64_t dds_rules_lost_in_transit = 0;
  std::uint64_t dds_peers_unauthorized = 0;      // DDS Security handshakes that failed
  std::uint64_t dds_rules_dropped_incoming = 0;  // the loop did not take them in time
  std::uint64_t dds_rules_dropped_outgoing = 0;  // the loop's outgoing queue was full
  std::size_t dds_rules_incoming_peak = 0;       // the deepest the incoming queue was
  std::size_t dds_rules_outgoing_peak = 0;       // and the outgoing one
  std::uint64_t dds_write_failures = 0;
  std::uint64_t dds_rule_write_retries = 0;  // refused rule writes tried again
  std::uint64_t dds_estimates_received = 0;
  std::uint64_t dds_states_published = 0;
  // New versions of the revocation list taken into use / refused while running.
  std::uint64_t dds_revocation_list_reloads = 0;
  std::uint64_t dds_revocation_list_refusals = 0;
  std::size_t dds_members = 0;  // other robots in the swarm at exit
};

std::string loop_summary_text(const ControlLoop& loop, const RunFacts& facts);
std::string loop_statistics_json(const ControlLoop& loop, const RunFacts& facts);

}  // namespace swarm::firmware_app
