// A one-line progress bar on stderr for the command-line tools, drawn only
// when stderr is a terminal (batch runs and logs stay clean).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <string_view>

namespace swarm::tools {

class TerminalProgressBar {
 public:
  TerminalProgressBar(bool enabled, std::size_t total)
      : enabled_(enabled && isatty(STDERR_FILENO) == 1), total_(total) {}

  bool enabled() const noexcept { return enabled_; }

  // Redraws when the percentage changed (or when done); `detail` follows
  // the counts, for example "accuracy 0.97".
  void update(std::size_t done, std::string_view detail = "") {
    if (!enabled_ || total_ == 0)
      return;
    const std::size_t percent = done * 100 / total_;
    if (percent == last_percent_ && done != total_)
      return;
    last_percent_ = percent;
    constexpr int kWidth = 40;
    const auto filled = static_cast<int>(percent * kWidth / 100);
    std::fprintf(stderr, "\r[%.*s%*s] %3zu%%  %zu/%zu  %.*s", filled,
                 "########################################", kWidth - filled, "", percent, done,
                 total_, static_cast<int>(detail.size()), detail.data());
    if (done == total_)
      std::fputc('\n', stderr);
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::size_t total_;
  std::size_t last_percent_ = 101;
};

}  // namespace swarm::tools
