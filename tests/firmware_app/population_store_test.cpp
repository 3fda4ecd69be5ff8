// The population file on disk: atomic saves, reads, setting corrupt files
// aside without ever overwriting one, and a save that survives SIGKILL at
// any moment.
#include "swarm/firmware_app/population_store.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "navigation_population.hpp"
#include "swarm/core/population_codec.hpp"

namespace swarm::firmware_app {
namespace {

namespace fs = std::filesystem;
using test_support::grown_learner;
using test_support::navigation_parameters;
using test_support::NavigationLearner;

std::vector<std::uint8_t> pattern(std::size_t n, std::uint8_t seed) {
  std::vector<std::uint8_t> bytes(n);
  for (std::size_t i = 0; i < n; ++i)
    bytes[i] = static_cast<std::uint8_t>(seed + i * 7);
  return bytes;
}

// (Not istreambuf_iterator: GCC 12 at -O3 warns -Wnull-dereference inside it.)
std::string text_of(const std::string& path) {
  const ReadResult read = read_whole_file(path);
  return {read.bytes.begin(), read.bytes.end()};
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// A fresh folder per test, removed afterwards (permissions restored first).
class PopulationStore : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern_path = ::testing::TempDir() + "swarm-store-XXXXXX";
    ASSERT_NE(::mkdtemp(pattern_path.data()), nullptr) << std::strerror(errno);
    folder_ = pattern_path;
    path_ = folder_ + "/population.bin";
  }
  void TearDown() override {
    ::chmod(folder_.c_str(), 0755);
    std::error_code ignored;
    fs::remove_all(folder_, ignored);
  }
  std::string folder_;
  std::string path_;
};

TEST_F(PopulationStore, SavesAndReadsBack) {
  const auto bytes = pattern(100000, 3);
  const SaveResult saved = save_file_atomically(path_, bytes);
  ASSERT_TRUE(saved) << saved.error;
  EXPECT_EQ(saved.bytes, bytes.size());
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
  EXPECT_EQ(fs::status(path_).permissions() & fs::perms::owner_write, fs::perms::owner_write);

  const ReadResult read = read_whole_file(path_);
  ASSERT_EQ(read.status, ReadResult::Status::kRead) << read.error;
  EXPECT_EQ(read.bytes, bytes);
  EXPECT_TRUE(read.error.empty());
}

TEST_F(PopulationStore, AnEmptyBufferIsAnEmptyFile) {
  ASSERT_TRUE(save_file_atomically(path_, {}));
  const ReadResult read = read_whole_file(path_);
  ASSERT_EQ(read.status, ReadResult::Status::kRead) << read.error;
  EXPECT_TRUE(read.bytes.empty());
}

TEST_F(PopulationStore, OverwriteKeepsOnlyTheNewContent) {
  ASSERT_TRUE(save_file_atomically(path_, pattern(50000, 1)));
  const auto smaller = pattern(1234, 2);
  const SaveResult saved = save_file_atomically(path_, smaller);
  ASSERT_TRUE(saved) << saved.error;
  const ReadResult read = read_whole_file(path_);
  ASSERT_EQ(read.status, ReadResult::Status::kRead) << read.error;
  EXPECT_EQ(read.bytes, smaller);
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
}

TEST_F(PopulationStore, OverwritesATemporaryFileLeftByAKilledSave) {
  write_text(path_ + ".tmp", std::string(70000, 'x'));  // longer than the new content
  const auto bytes = pattern(300, 4);
  ASSERT_TRUE(save_file_atomically(path_, bytes));
  EXPECT_EQ(read_whole_file(path_).bytes, bytes);
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
}

TEST_F(PopulationStore, ReadOfAMissingFileIsAbsentNotAFailure) {
  const ReadResult read = read_whole_file(path_);
  EXPECT_EQ(read.status, ReadResult::Status::kAbsent);
  EXPECT_TRUE(read.bytes.empty());
  EXPECT_TRUE(read.error.empty());
}

TEST_F(PopulationStore, ReadFailuresNameTheFile) {
  // A folder opens but cannot be read.
  ReadResult read = read_whole_file(folder_);
  EXPECT_EQ(read.status, ReadResult::Status::kFailed);
  EXPECT_EQ(read.error.rfind(folder_ + ": cannot read", 0), 0U) << read.error;
  // A parent that is a file is a wrong path, not a first start.
  write_text(path_, "abc");
  read = read_whole_file(path_ + "/inner");
  EXPECT_EQ(read.status, ReadResult::Status::kFailed);
  EXPECT_NE(read.error.find("Not a directory"), std::string::npos) << read.error;
  // Longer than the bound.
  ASSERT_TRUE(save_file_atomically(path_, pattern(40000, 5)));
  read = read_whole_file(path_, 39999);
  EXPECT_EQ(read.status, ReadResult::Status::kFailed);
  EXPECT_TRUE(read.bytes.empty());
  EXPECT_NE(read.error.find("longer than 39999 bytes"), std::string::npos) << read.error;
  EXPECT_EQ(read_whole_file(path_, 40000).bytes.size(), 40000U);
}

TEST_F(PopulationStore, SaveUnderAFileFailsWithAMessageAndCreatesNothing) {
  const std::string not_a_folder = folder_ + "/plain-file";
  write_text(not_a_folder, "abc");
  const std::string path = not_a_folder + "/population.bin";
  const SaveResult saved = save_file_atomically(path, pattern(10, 0));
  EXPECT_FALSE(saved);
  EXPECT_EQ(saved.bytes, 0U);
  EXPECT_EQ(saved.error, path + ": creating " + path + ".tmp failed: Not a directory");
  EXPECT_EQ(text_of(not_a_folder), "abc");
}

TEST_F(PopulationStore, SaveInAReadOnlyFolderKeepsTheOldFile) {
  const auto old_bytes = pattern(5000, 6);
  ASSERT_TRUE(save_file_atomically(path_, old_bytes));
  ASSERT_EQ(::chmod(folder_.c_str(), 0555), 0);
  if (::access(folder_.c_str(), W_OK) == 0) {
    // root (CAP_DAC_OVERRIDE) writes anyway; the failed write below covers
    // the same promise for every user.
    GTEST_SKIP() << "folder permissions are not enforced for this user";
  }
  const SaveResult saved = save_file_atomically(path_, pattern(100, 7));
  EXPECT_FALSE(saved);
  EXPECT_NE(saved.error.find("Permission denied"), std::string::npos) << saved.error;
  EXPECT_EQ(read_whole_file(path_).bytes, old_bytes);
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
}

// The write itself fails part way (a full disk, here a file size limit that
// binds root too); the old file stays and the partial temporary is removed.
TEST_F(PopulationStore, FailedWriteKeepsTheOldFileAndRemovesTheTemporary) {
  const auto old_bytes = pattern(3000, 8);
  ASSERT_TRUE(save_file_atomically(path_, old_bytes));
  const auto new_bytes = pattern(200000, 9);
  // In a child, so that the limit does not bind the test runner's output.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // EFBIG from write(2) instead of a signal
    const rlimit limit{65536, 65536};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const SaveResult saved = save_file_atomically(path_, new_bytes);
    const bool named =
        saved.error == path_ + ": writing " + path_ + ".tmp failed: " + std::strerror(EFBIG);
    ::_exit(saved ? 1 : (named ? 0 : 2));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the save succeeded; 2: unexpected message";
  EXPECT_EQ(read_whole_file(path_).bytes, old_bytes);
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
}

std::chrono::system_clock::time_point march_5_2024_060708() {
  using namespace std::chrono;
  return sys_days{year{2024} / 3 / 5} + hours{6} + minutes{7} + seconds{8};
}

TEST_F(PopulationStore, SetAsideUsesTheUtcStamp) {
  write_text(path_, "corrupt");
  const SetAsideResult moved = set_aside_corrupt_file(path_, march_5_2024_060708());
  ASSERT_TRUE(moved) << moved.error;
  EXPECT_EQ(moved.moved_to, path_ + ".corrupt-20240305T060708Z");
  EXPECT_EQ(text_of(moved.moved_to), "corrupt");
  EXPECT_FALSE(fs::exists(path_));
}

TEST_F(PopulationStore, SetAsideNeverOverwritesAnEarlierCorruptFile) {
  const std::string stamp = path_ + ".corrupt-20240305T060708Z";
  write_text(stamp, "first");
  write_text(stamp + "-1", "second");
  write_text(path_, "third");
  SetAsideResult moved = set_aside_corrupt_file(path_, march_5_2024_060708());
  ASSERT_TRUE(moved) << moved.error;
  EXPECT_EQ(moved.moved_to, stamp + "-2");
  write_text(path_, "fourth");
  moved = set_aside_corrupt_file(path_, march_5_2024_060708());
  ASSERT_TRUE(moved) << moved.error;
  EXPECT_EQ(moved.moved_to, stamp + "-3");
  EXPECT_EQ(text_of(stamp), "first");
  EXPECT_EQ(text_of(stamp + "-1"), "second");
  EXPECT_EQ(text_of(stamp + "-2"), "third");
  EXPECT_EQ(text_of(stamp + "-3"), "fourth");
  EXPECT_FALSE(fs::exists(path_));
}

TEST_F(PopulationStore, SetAsideWithTheWallClock) {
  write_text(path_, "corrupt");
  const SetAsideResult moved = set_aside_corrupt_file(path_);
  ASSERT_TRUE(moved) << moved.error;
  // PATH.corrupt-YYYYmmddTHHMMSSZ
  const std::string prefix = path_ + ".corrupt-";
  ASSERT_EQ(moved.moved_to.size(), prefix.size() + 16);
  EXPECT_EQ(moved.moved_to.rfind(prefix, 0), 0U);
  EXPECT_EQ(moved.moved_to[prefix.size() + 8], 'T');
  EXPECT_EQ(moved.moved_to.back(), 'Z');
  EXPECT_EQ(text_of(moved.moved_to), "corrupt");
}

TEST_F(PopulationStore, SetAsideOfAMissingFileFails) {
  const SetAsideResult moved = set_aside_corrupt_file(path_, march_5_2024_060708());
  EXPECT_FALSE(moved);
  EXPECT_TRUE(moved.moved_to.empty());
  EXPECT_NE(moved.error.find("No such file or directory"), std::string::npos) << moved.error;
}

// Both ways of renaming without replacing: renameat2 and the link + unlink
// fall-back for file systems without RENAME_NOREPLACE.
TEST_F(PopulationStore, RenameWithoutReplacingRefusesAnExistingName) {
  for (const bool use_renameat2 : {true, false}) {
    SCOPED_TRACE(use_renameat2 ? "renameat2" : "link + unlink");
    const std::string from = folder_ + "/from";
    const std::string taken = folder_ + "/taken";
    const std::string free = folder_ + "/free";
    write_text(from, "moving");
    write_text(taken, "keep me");
    EXPECT_EQ(detail::rename_without_replacing(from, taken, use_renameat2), EEXIST);
    EXPECT_EQ(text_of(taken), "keep me");
    EXPECT_EQ(text_of(from), "moving");
    EXPECT_EQ(detail::rename_without_replacing(from, free, use_renameat2), 0);
    EXPECT_EQ(text_of(free), "moving");
    EXPECT_FALSE(fs::exists(from));
    EXPECT_EQ(detail::rename_without_replacing(from, folder_ + "/x", use_renameat2), ENOENT);
    fs::remove(taken);
    fs::remove(free);
  }
}

// A child saves two valid populations of different sizes in turn, as fast
// as it can, and is SIGKILLed at random moments. After every kill the file
// must be exactly one of the two, and must load. (SIGKILL checks the order
// of the steps; the fsyncs, which only matter for power loss, are not
// tested here.)
TEST_F(PopulationStore, SurvivesSigkillAtAnyMomentOfASave) {
  const auto small = grown_learner(21, 100);
  const auto large = grown_learner(22, 4000);
  const std::vector<std::uint8_t> small_bytes = core::save_population(*small);
  const std::vector<std::uint8_t> large_bytes = core::save_population(*large);
  ASSERT_LT(small_bytes.size() * 4, large_bytes.size());
  ASSERT_TRUE(save_file_atomically(path_, small_bytes));

  auto loaded = std::make_unique<NavigationLearner>(navigation_parameters(1));
  // Kill moments spread over two rounds of saves, whatever this disk's
  // fsync costs, so that kills land in every step of both saves.
  const auto round_start = std::chrono::steady_clock::now();
  ASSERT_TRUE(save_file_atomically(path_, large_bytes));
  ASSERT_TRUE(save_file_atomically(path_, small_bytes));
  const auto round_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now() - round_start)
                            .count();
  std::mt19937 random(20240305);
  std::uniform_int_distribution<std::int64_t> delay_ns(
      0, std::max<std::int64_t>(2 * static_cast<std::int64_t>(round_ns), 1'000'000));
  int kept = 0;            // kills before the child's first rename
  int changed = 0;         // kills after it
  int temporary_left = 0;  // kills between creating PATH.tmp and renaming it
  bool file_is_small = true;
  constexpr int kKills = 30;
  for (int kill = 0; kill < kKills; ++kill) {
    SCOPED_TRACE("kill " + std::to_string(kill));
    // The child starts with the population the file does not hold, so
    // that an early kill and a late one leave different files.
    const std::vector<std::uint8_t>& first = file_is_small ? large_bytes : small_bytes;
    const std::vector<std::uint8_t>& second = file_is_small ? small_bytes : large_bytes;
    // The kill moment counts from when the child runs (a fork under an
    // emulator takes longer than a round of saves).
    std::array<int, 2> started{};
    ASSERT_EQ(::pipe(started.data()), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      const char ready = 1;
      if (::write(started[1], &ready, 1) != 1)
        ::_exit(1);
      for (;;) {
        if (!save_file_atomically(path_, first) || !save_file_atomically(path_, second))
          ::_exit(1);
      }
    }
    char ready = 0;
    ASSERT_EQ(::read(started[0], &ready, 1), 1);
    ::close(started[0]);
    ::close(started[1]);
    const std::int64_t ns = delay_ns(random);
    timespec delay{};
    delay.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
    delay.tv_nsec = static_cast<long>(ns % 1'000'000'000);
    ::nanosleep(&delay, nullptr);
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child's save failed";

    if (fs::exists(path_ + ".tmp"))
      ++temporary_left;
    const ReadResult read = read_whole_file(path_);
    ASSERT_EQ(read.status, ReadResult::Status::kRead) << read.error;
    const bool is_small = read.bytes == small_bytes;
    const bool is_large = read.bytes == large_bytes;
    ASSERT_TRUE(is_small || is_large) << read.bytes.size() << " bytes, neither population";
    (is_small == file_is_small ? kept : changed) += 1;
    file_is_small = is_small;
    const auto load = core::load_population(*loaded, read.bytes);
    ASSERT_TRUE(load) << load.error;
    EXPECT_EQ(core::save_population(*loaded), read.bytes);
  }
  // The kills landed before, during and after saves.
  EXPECT_GT(kept, 0);
  EXPECT_GT(changed, 0);
  EXPECT_GT(temporary_left, 0);
  ::testing::Test::RecordProperty("kills_before_rename", kept);
  ::testing::Test::RecordProperty("kills_after_rename", changed);
  ::testing::Test::RecordProperty("kills_leaving_tmp", temporary_left);
  ::testing::Test::RecordProperty("round_of_saves_ns", std::to_string(round_ns));

  // The next save replaces whatever temporary a kill left.
  ASSERT_TRUE(save_file_atomically(path_, large_bytes));
  EXPECT_FALSE(fs::exists(path_ + ".tmp"));
  EXPECT_EQ(read_whole_file(path_).bytes, large_bytes);
}

}  // namespace
}  // namespace swarm::firmware_app
