// Reads a whole file into a string (sim's file loaders: mazes, scenarios).
#pragma once

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace swarm::sim {

// The file's bytes, or nullopt when it cannot be opened or read.
inline std::optional<std::string> read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return std::nullopt;
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad())
    return std::nullopt;
  return std::move(contents).str();
}

}  // namespace swarm::sim
