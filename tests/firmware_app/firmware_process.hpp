// A program started by a firmware test (firmware_app, swarm_dds), its
// output in files; killed when the object goes. FIRMWARE_APP_PATH and
// SWARM_TEST_EMULATOR (the emulator command, words joined by "|") come from
// tests/firmware_app/CMakeLists.txt.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace swarm::firmware_app::testing {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A started firmware_app; its output goes to files in the test's folder.
class FirmwareProcess {
 public:
  // firmware_app --config CONFIG --stats FOLDER/TAG.json, through the
  // emulator in cross builds.
  FirmwareProcess(const fs::path& folder, const fs::path& config, const std::string& tag)
      : FirmwareProcess(folder, tag, true,
                        {FIRMWARE_APP_PATH, "--config", config.string(), "--stats",
                         (folder / (tag + ".json")).string()}) {}
  // Any program; `emulated`: prefixed with the cross build's emulator.
  FirmwareProcess(const fs::path& folder, const std::string& tag, bool emulated,
                  std::vector<std::string> program)
      : out_(folder / (tag + ".out")),
        err_(folder / (tag + ".err")),
        stats_(folder / (tag + ".json")) {
    std::vector<std::string> args;
    std::stringstream emulator(SWARM_TEST_EMULATOR);
    for (std::string part; emulated && std::getline(emulator, part, '|');) {
      if (!part.empty())
        args.push_back(part);
    }
    args.insert(args.end(), program.begin(), program.end());
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int spawned = posix_spawnp(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0)
      throw std::runtime_error("cannot start " + args.front());
  }
  ~FirmwareProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int number) const { ::kill(pid_, number); }
  // The exit code, or -signal; nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      std::this_thread::sleep_for(5ms);
    }
    return std::nullopt;
  }
  std::string out() const { return read_text(out_); }
  std::string err() const { return read_text(err_); }
  std::string stats() const { return read_text(stats_); }

 private:
  fs::path out_, err_, stats_;
  pid_t pid_ = -1;
};

}  // namespace swarm::firmware_app::testing
