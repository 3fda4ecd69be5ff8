// The learned population on the robot's disk: saved atomically (write
// FILE.tmp, fsync it, rename it over FILE, fsync the folder), so that at any
// moment, SIGKILL and power loss included, FILE is either the previous save
// or the new one, never a mixture. A file that fails to load (truncated,
// corrupt, another learner's) is reported and set aside as
// FILE.corrupt-YYYYmmddTHHMMSS (never overwritten, never deleted), and the
// robot starts with an empty population. Runs on the main thread (it does
// file I/O and allocates); the control thread only fills a
// PopulationSnapshot.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace swarm::firmware_app {

struct SaveResult {
  std::string error;  // "FILE: what failed: strerror"; empty on success
  std::size_t bytes = 0;
  explicit operator bool() const noexcept { return error.empty(); }
};

// Writes `bytes` to `path` atomically (see above). On failure the previous
// file is untouched and the temporary file is removed.
SaveResult save_file_atomically(const std::string& path, std::span<const std::uint8_t> bytes);

struct ReadResult {
  enum class Status { kRead, kAbsent, kFailed };
  Status status = Status::kAbsent;
  std::vector<std::uint8_t> bytes;
  std::string error;  // kFailed: "FILE: cannot read: strerror"
};

// Reads a whole file; a missing file is kAbsent (a robot's first start).
ReadResult read_whole_file(const std::string& path);

struct SetAsideResult {
  std::string moved_to;  // where the file went; empty on failure
  std::string error;
  explicit operator bool() const noexcept { return error.empty(); }
};

// Renames `path` to PATH.corrupt-STAMP (STAMP from the wall clock, UTC; a
// numeric suffix is added if that name exists), so that nothing is lost.
SetAsideResult set_aside_corrupt_file(const std::string& path);

}  // namespace swarm::firmware_app
