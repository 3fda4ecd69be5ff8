// The learned population on the robot's disk: saved atomically (write
// FILE.tmp, fsync it, rename it over FILE, fsync the folder), so that at any
// moment, SIGKILL and power loss included, FILE is either the previous save
// or the new one, never a mixture. A file that fails to load (truncated,
// corrupt, another learner's) is reported and set aside as
// FILE.corrupt-YYYYmmddTHHMMSSZ (never overwritten, never deleted), and the
// robot starts with an empty population. Runs on the main thread (it does
// file I/O and allocates); the control thread only fills a
// PopulationSnapshot (population_snapshot.hpp).
#pragma once

#include <chrono>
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

// Writes `bytes` to `path` atomically (see above). A failure before the
// rename leaves the previous file untouched and removes the temporary file;
// a failure after it (fsync of the folder) leaves the new content in place,
// only its durability across power loss is not confirmed. A PATH.tmp left by
// a killed process is overwritten; one writer per PATH at a time (the
// temporary file's name is fixed, so that a crash leaves at most one).
SaveResult save_file_atomically(const std::string& path, std::span<const std::uint8_t> bytes);

// More than any population file of this program (a 4096-rule population is
// about 330 KB): a bound so that a wrong path (a device, a huge file) fails
// instead of filling the memory.
inline constexpr std::size_t kMaxStoredFileBytes = std::size_t{64} << 20U;

struct ReadResult {
  enum class Status { kRead, kAbsent, kFailed };
  Status status = Status::kAbsent;
  std::vector<std::uint8_t> bytes;
  std::string error;  // kFailed: "FILE: cannot read: strerror"
};

// Reads a whole file; a missing file is kAbsent (a robot's first start).
// A file longer than `max_bytes` is kFailed.
ReadResult read_whole_file(const std::string& path, std::size_t max_bytes = kMaxStoredFileBytes);

struct SetAsideResult {
  std::string moved_to;  // where the file went; empty on failure
  std::string error;
  explicit operator bool() const noexcept { return error.empty(); }
};

// Renames `path` to PATH.corrupt-STAMP (STAMP from the wall clock, UTC,
// YYYYmmddTHHMMSSZ; -1, -2, ... appended if that name exists), so that
// nothing is lost. An existing file is never replaced, even when another
// process creates the same name at the same moment.
SetAsideResult set_aside_corrupt_file(const std::string& path);
// The same with the stamp taken from `now` (tests, replays).
SetAsideResult set_aside_corrupt_file(const std::string& path,
                                      std::chrono::system_clock::time_point now);

namespace detail {

// Gives `from` the name `to` unless `to` exists; 0 or an errno value
// (EEXIST when `to` exists). With `use_renameat2` it tries
// renameat2(RENAME_NOREPLACE) first and falls back to link + unlink where
// the file system does not support it; without, it uses link + unlink only
// (so that tests can run the fall-back).
int rename_without_replacing(const std::string& from, const std::string& to,
                             bool use_renameat2 = true) noexcept;

}  // namespace detail

}  // namespace swarm::firmware_app
