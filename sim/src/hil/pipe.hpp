// A pipe whose ends close with it (both close-on-exec): the HIL plant's
// pipes to the programs it starts (network_topology.cpp reads their
// output; firmware_fleet.cpp holds the firmware's lifeline).
#pragma once

#include <fcntl.h>
#include <unistd.h>

namespace swarm::sim::hil {

class Pipe {
 public:
  Pipe() {
    if (::pipe2(fds_, O_CLOEXEC) != 0) {
      fds_[0] = fds_[1] = -1;
    }
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  ~Pipe() {
    close_read();
    close_write();
  }
  bool ok() const { return fds_[0] >= 0 && fds_[1] >= 0; }
  int read_end() const { return fds_[0]; }
  int write_end() const { return fds_[1]; }
  void close_read() { close_fd(fds_[0]); }
  void close_write() { close_fd(fds_[1]); }
  // Moves an end numbered `fd` or lower above it (close-on-exec kept), so
  // that a child's file actions that set descriptors up to `fd` leave both
  // ends alone; false (errno set) when an end could not be moved.
  bool keep_above(int fd) {
    for (int& end : fds_) {
      if (end < 0 || end > fd)
        continue;
      const int moved = ::fcntl(end, F_DUPFD_CLOEXEC, fd + 1);
      if (moved < 0)
        return false;
      ::close(end);
      end = moved;
    }
    return true;
  }

 private:
  static void close_fd(int& fd) {
    if (fd >= 0) {
      ::close(fd);
      fd = -1;
    }
  }
  int fds_[2] = {-1, -1};
};

}  // namespace swarm::sim::hil
