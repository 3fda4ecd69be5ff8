#include "swarm/firmware_app/population_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace swarm::firmware_app {
namespace {

std::string failure(const std::string& path, const std::string& step, int error) {
  return path + ": " + step + " failed: " + std::strerror(error);
}

// The folder that holds `path`, for the fsync that makes a rename durable.
std::string parent_folder(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos)
    return ".";
  if (slash == 0)
    return "/";
  return path.substr(0, slash);
}

// write(2) may write less than asked (signals, pipes, quotas) and may be
// interrupted before writing anything; both are retried. 0 or an errno.
int write_all(int fd, std::span<const std::uint8_t> bytes) noexcept {
  const std::uint8_t* next = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, next, left);
    if (n < 0) {
      if (errno == EINTR)
        continue;
      return errno;
    }
    if (n == 0)
      return EIO;  // no progress and no error: do not spin
    next += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

int fsync_retrying(int fd) noexcept {
  while (::fsync(fd) != 0) {
    if (errno != EINTR)
      return errno;
  }
  return 0;
}

// On Linux the descriptor is released even when close(2) reports EINTR, so
// it must not be retried (a retry could close a descriptor another thread
// has just opened); the data were already flushed by fsync.
int close_once(int fd) noexcept {
  if (::close(fd) != 0 && errno != EINTR)
    return errno;
  return 0;
}

// Makes the last rename in `folder` durable. 0 or an errno.
int fsync_folder(const std::string& folder, std::string& step) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    step = "opening folder " + folder;
    return errno;
  }
  int error = fsync_retrying(fd);
  // A few file systems cannot fsync a folder at all (EINVAL); there the
  // rename is as durable as that file system makes it, and saving still
  // works.
  if (error == EINVAL)
    error = 0;
  if (error != 0)
    step = "fsync of folder " + folder;
  ::close(fd);
  return error;
}

std::string utc_stamp(std::chrono::system_clock::time_point now) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  std::tm utc{};
  ::gmtime_r(&seconds, &utc);
  char text[32];
  const std::size_t n = std::strftime(text, sizeof text, "%Y%m%dT%H%M%SZ", &utc);
  return {text, n};
}

// The numeric suffixes tried after the plain stamp; far more corrupt files
// in one second than any robot makes, and a bound so the loop ends.
constexpr int kMaxSetAsideSuffix = 1000;

}  // namespace

SaveResult save_file_atomically(const std::string& path, std::span<const std::uint8_t> bytes) {
  SaveResult result;
  const std::string tmp = path + ".tmp";
  // Until the rename, `path` itself is not touched: every failure up to
  // there only has to remove the temporary file.
  auto fail_before_rename = [&](const std::string& step, int error) {
    ::unlink(tmp.c_str());
    result.error = failure(path, step, error);
    return result;
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    return fail_before_rename("creating " + tmp, errno);
  if (const int error = write_all(fd, bytes); error != 0) {
    ::close(fd);
    return fail_before_rename("writing " + tmp, error);
  }
  // Without this fsync the rename could reach the disk before the data,
  // and a power loss would leave `path` empty or short.
  if (const int error = fsync_retrying(fd); error != 0) {
    ::close(fd);
    return fail_before_rename("fsync of " + tmp, error);
  }
  if (const int error = close_once(fd); error != 0)
    return fail_before_rename("closing " + tmp, error);
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    return fail_before_rename("renaming " + tmp, errno);
  std::string step;
  if (const int error = fsync_folder(parent_folder(path), step); error != 0) {
    result.error = failure(path, step, error);
    return result;
  }
  result.bytes = bytes.size();
  return result;
}

ReadResult read_whole_file(const std::string& path, std::size_t max_bytes) {
  ReadResult result;
  auto fail = [&](const std::string& what, int error) {
    result.status = ReadResult::Status::kFailed;
    result.bytes.clear();
    result.error = path + ": " + what + ": " + std::strerror(error);
    return result;
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) {
      result.status = ReadResult::Status::kAbsent;
      return result;
    }
    return fail("cannot read", errno);
  }
  // The size is only a hint for the buffer: the file is read to its end,
  // whatever length it has by then.
  struct stat info {};
  if (::fstat(fd, &info) == 0 && S_ISREG(info.st_mode) && info.st_size > 0)
    result.bytes.reserve(std::min(static_cast<std::size_t>(info.st_size), max_bytes));
  std::uint8_t chunk[16384];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR)
        continue;
      const int error = errno;
      ::close(fd);
      return fail("cannot read", error);
    }
    if (n == 0)
      break;
    if (result.bytes.size() + static_cast<std::size_t>(n) > max_bytes) {
      ::close(fd);
      return fail("cannot read: longer than " + std::to_string(max_bytes) + " bytes", EFBIG);
    }
    result.bytes.insert(result.bytes.end(), chunk, chunk + n);
  }
  ::close(fd);
  result.status = ReadResult::Status::kRead;
  return result;
}

namespace detail {

int rename_without_replacing(const std::string& from, const std::string& to,
                             bool use_renameat2) noexcept {
#ifdef RENAME_NOREPLACE
  if (use_renameat2) {
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0)
      return 0;
    // EINVAL: this file system has no RENAME_NOREPLACE; ENOSYS: the kernel
    // has no renameat2. Both fall through to link + unlink.
    if (errno != EINVAL && errno != ENOSYS)
      return errno;
  }
#else
  (void)use_renameat2;
#endif
  // link(2) fails with EEXIST instead of replacing `to`, which is the
  // guarantee wanted; between link and unlink the file has both names,
  // and nothing is lost if the process dies there.
  if (::link(from.c_str(), to.c_str()) != 0)
    return errno;
  if (::unlink(from.c_str()) != 0) {
    const int error = errno;
    ::unlink(to.c_str());  // undo: the file keeps its one old name
    return error;
  }
  return 0;
}

}  // namespace detail

SetAsideResult set_aside_corrupt_file(const std::string& path) {
  return set_aside_corrupt_file(path, std::chrono::system_clock::now());
}

SetAsideResult set_aside_corrupt_file(const std::string& path,
                                      std::chrono::system_clock::time_point now) {
  SetAsideResult result;
  const std::string base = path + ".corrupt-" + utc_stamp(now);
  for (int suffix = 0; suffix <= kMaxSetAsideSuffix; ++suffix) {
    const std::string candidate = suffix == 0 ? base : base + "-" + std::to_string(suffix);
    const int error = detail::rename_without_replacing(path, candidate);
    if (error == EEXIST)
      continue;
    if (error != 0) {
      result.error = failure(path, "setting aside as " + candidate, error);
      return result;
    }
    // Best effort: if the rename is lost in a power cut, the file is found
    // under its old name at the next start and set aside again.
    std::string step;
    (void)fsync_folder(parent_folder(path), step);
    result.moved_to = candidate;
    return result;
  }
  result.error = path + ": setting aside failed: " + base + " and its suffixes up to -" +
                 std::to_string(kMaxSetAsideSuffix) + " all exist";
  return result;
}

}  // namespace swarm::firmware_app
