// candump log files: the text format can-utils' `candump -L` / `candump -l`
// write and `canplayer` / `log2asc` read, one classic CAN frame per line:
//
//   (SECONDS.MICROSECONDS) INTERFACE FRAME [T|R]
//   (1436509052.249713) vcan0 123#1122334455667788
//
// SECONDS are decimal (candump pads them to 10 digits), MICROSECONDS exactly 6
// digits; the timestamp is CLOCK_REALTIME. INTERFACE is the name candump
// prints (can0, vcan0, a simulated bus name). FRAME is cansend's syntax:
//   123#11223344        standard id: 3 hex digits (000..7FF), 0..8 data bytes
//   12345678#11         extended id: 8 hex digits (00000000..1FFFFFFF)
//   20000040#00...      error frame: 8 digits with CAN_ERR_FLAG (0x20000000) set
//   123#R  123#R5       remote frame, optionally with its length digit 0..8
//   123#11.22.33        '.' may separate two bytes (cansend); candump writes none
//   123#1122334455667788_E   an 8-byte frame's raw DLC 9..F (len8_dlc)
// Hex digits in either case; fields separated by spaces or tabs. The optional
// last token is candump -x's direction marker (T transmitted, R received).
// CAN FD (`123##1...`) and CAN XL frames are rejected with a clear error:
// this project's buses are classic CAN.
//
// The format and parse functions are pure, never allocate and never throw;
// the caller owns the buffers (the PX4 split: codec here, I/O shells below).
// CandumpWriter and CandumpReader are those I/O shells for files, and
// replay_candump() plays a log onto a CanPort with its original timing.
#pragma once

#include <linux/can.h>

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "swarm/drivers/can_port.hpp"

namespace swarm::drivers {

// Longest interface name a line may carry: Linux allows 15 characters, a
// simulated bus name kSimBusNameLength (48). log2asc reads at most 21.
inline constexpr std::size_t kMaxCandumpInterfaceLength = 48;
// A buffer of this many characters always holds a line format_candump_line
// writes: "(" 10 digits "." 6 digits ") " interface " " 8 digits "#" 16 hex "_X".
inline constexpr std::size_t kCandumpLineCapacity = 19 + 1 + kMaxCandumpInterfaceLength + 1 + 27;
// Longest line CandumpReader accepts (lines may use '.' separators and runs of
// blanks, so this is more than kCandumpLineCapacity).
inline constexpr std::size_t kMaxCandumpReadLineLength = 256;

// Writes `frame` as one candump line (without the newline) into `out` and
// returns its length. Returns 0, writing nothing useful, if `out` is smaller
// than the line or the input cannot be written as a line that parses back to
// the same frame (candump_format_problem() says why).
std::size_t format_candump_line(const can_frame& frame, std::int64_t timestamp_ns,
                                std::string_view interface, std::span<char> out) noexcept;

// Why (frame, timestamp, interface) cannot be written as a candump line, as a
// string literal; nullptr if it can. Refused: can_dlc > 8, a negative
// timestamp, an interface name that is empty, longer than
// kMaxCandumpInterfaceLength or has a blank, '#', '(' or ')' or a non-printable
// character, id bits above 7FF in a standard frame, an error frame that also
// carries the extended or remote flag.
const char* candump_format_problem(const can_frame& frame, std::int64_t timestamp_ns,
                                   std::string_view interface) noexcept;

// Why a line or frame token was rejected.
enum class CandumpParseError : std::uint8_t {
  kNone = 0,
  kMissingTimestamp,   // the line does not start with '('
  kBadTimestamp,       // not "(SECONDS.UUUUUU)", or out of range
  kMissingInterface,   // nothing after the timestamp
  kBadInterface,       // too long, or a character an interface name cannot have
  kMissingFrame,       // nothing after the interface
  kBadId,              // not 3 or 8 hex digits followed by '#'
  kIdOutOfRange,       // above 7FF (3 digits) or 1FFFFFFF (8 digits, no error flag)
  kNotHex,             // a character that is not a hex digit
  kOddDigitCount,      // a data byte with one hex digit
  kBadSeparator,       // '.' not between two bytes
  kTooManyDataBytes,   // more than 8 data bytes
  kBadRemoteFrame,     // remote length not 0..8, or an error frame marked remote
  kBadLen8Dlc,         // '_' not after 8 bytes, or not followed by one digit 9..F
  kUnsupportedFormat,  // CAN FD ("##") or CAN XL
  kTrailingGarbage,    // text after the frame that is not a direction marker
};

// A parsed frame token (cansend's ID#DATA).
struct CanFrameTokenResult {
  can_frame frame{};  // all zero unless error == kNone
  CandumpParseError error = CandumpParseError::kNone;
  const char* message = "";  // a string literal saying what is wrong ("" if nothing)
  std::size_t column = 0;    // 1-based column of the first bad character; 0 if none
  explicit operator bool() const noexcept { return error == CandumpParseError::kNone; }
};

// A parsed candump line. On failure every field but error, message and column
// is zero or empty: nothing half-parsed leaks out.
struct CandumpParseResult {
  can_frame frame{};
  std::int64_t timestamp_ns = 0;  // CLOCK_REALTIME, a whole number of microseconds
  std::string_view interface;     // points into the parsed line
  char direction = '\0';          // 'T' or 'R' if the line has candump -x's marker
  CandumpParseError error = CandumpParseError::kNone;
  const char* message = "";
  std::size_t column = 0;  // 1-based column in the line
  explicit operator bool() const noexcept { return error == CandumpParseError::kNone; }
};

// Parses cansend's frame syntax (the FRAME field of a line), e.g. "123#R" or
// "12345678#11.22". Never allocates.
CanFrameTokenResult parse_can_frame_token(std::string_view token) noexcept;

// Parses one line (without its newline). Never allocates.
CandumpParseResult parse_candump_line(std::string_view line) noexcept;

// Writes a candump log file through a buffered FILE. Not thread-safe.
//   CandumpWriter log;
//   if (!log.open(path)) fail(log.error());
//   log.write(received, port.interface_name()); ... ; if (!log.close()) fail(log.error());
enum class CandumpWriteStatus : std::uint8_t {
  kWritten,
  kUnformattable,  // candump_format_problem() refused the frame; nothing written
  kFailed,         // an I/O error (now or earlier); error() says which
};

class CandumpWriter {
 public:
  CandumpWriter() = default;
  ~CandumpWriter();  // closes; an error at that point is lost, so call close()
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;

  // Creates or truncates `path`. Allocates. False with error() on failure.
  bool open(const std::string& path);
  [[nodiscard]] bool is_open() const noexcept { return file_ != nullptr; }

  CandumpWriteStatus write(const can_frame& frame, std::int64_t timestamp_ns,
                           std::string_view interface) noexcept;
  // Records a frame a port returned, stamped with its receive time.
  CandumpWriteStatus write(const ReceivedFrame& received, std::string_view interface) noexcept {
    return write(received.frame, received.timestamp_ns, interface);
  }
  // Hands buffered lines to the kernel. False with error() on failure.
  bool flush() noexcept;
  // Flushes and closes; false with error() if any write, the flush or the
  // close failed (a full disk often shows only here).
  bool close() noexcept;

  // "PATH: what went wrong" for the last failure; empty if none.
  [[nodiscard]] std::string_view error() const noexcept { return {message_, message_length_}; }
  [[nodiscard]] std::uint64_t frames_written() const noexcept { return frames_written_; }

 private:
  static constexpr std::size_t kMessageCapacity = 512;

  void set_message(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));
  void fail(const char* what, int error_number) noexcept;

  std::FILE* file_ = nullptr;
  std::string path_;
  bool failed_ = false;
  std::uint64_t frames_written_ = 0;
  char message_[kMessageCapacity] = {};
  std::size_t message_length_ = 0;
};

// Reads a candump log file line by line. Empty lines, lines of blanks and
// lines starting with '#' are comments and skipped. Every other line must
// parse: a bad line is reported (kBadLine, error() says "PATH:LINE: what is
// wrong (column C)") and counted, and the caller decides whether to stop or
// to call next() again; no line is dropped silently. Lines may end in "\n"
// or "\r\n"; the last line needs no newline. Not thread-safe.
enum class CandumpReadStatus : std::uint8_t {
  kFrame,    // `out` holds the next frame
  kEnd,      // no more lines
  kBadLine,  // the line at line_number() is malformed; next() continues after it
  kFailed,   // reading failed (error() says why); the reader is done
};

class CandumpReader {
 public:
  // One frame line. `interface` points into the reader's buffer and stays
  // valid until the next call of next().
  struct Record {
    can_frame frame{};
    std::int64_t timestamp_ns = 0;
    std::string_view interface;
    char direction = '\0';
    std::size_t line = 0;
  };

  CandumpReader() = default;
  ~CandumpReader();
  CandumpReader(const CandumpReader&) = delete;
  CandumpReader& operator=(const CandumpReader&) = delete;

  // Opens `path`. Allocates. False with error() "PATH:0: cannot open: ..." on failure.
  bool open(const std::string& path);
  [[nodiscard]] bool is_open() const noexcept { return fd_ >= 0; }

  CandumpReadStatus next(Record& out) noexcept;

  // What went wrong with the last kBadLine or kFailed (or open); empty if nothing.
  [[nodiscard]] std::string_view error() const noexcept { return {message_, message_length_}; }
  // Line number of the last line read (1-based).
  [[nodiscard]] std::size_t line_number() const noexcept { return line_number_; }
  [[nodiscard]] std::uint64_t frames_read() const noexcept { return frames_read_; }
  [[nodiscard]] std::uint64_t bad_lines() const noexcept { return bad_lines_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  static constexpr std::size_t kBufferSize = std::size_t{64} * 1024;
  static constexpr std::size_t kMessageCapacity = 512;

  // Next raw line into `line`; false at the end or on a read error.
  bool next_line(std::string_view& line, bool& too_long) noexcept;
  void set_message(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));

  int fd_ = -1;
  std::string path_;
  std::unique_ptr<char[]> buffer_;
  std::size_t begin_ = 0;  // unread bytes are buffer_[begin_, end_)
  std::size_t end_ = 0;
  bool end_of_file_ = false;
  bool failed_ = false;
  std::size_t line_number_ = 0;
  std::uint64_t frames_read_ = 0;
  std::uint64_t bad_lines_ = 0;
  char message_[kMessageCapacity] = {};
  std::size_t message_length_ = 0;
};

// How replay_candump() paces the frames.
enum class ReplayTiming : std::uint8_t {
  kOriginal,          // frame k at start + (t_k - t_0), as canplayer does
  kAsFastAsPossible,  // ignore the timestamps
};

enum class BadLinePolicy : std::uint8_t {
  kStop,          // the first bad line ends the replay with an error
  kSkipAndCount,  // skip it, count it in ReplayResult::bad_lines, tell on_bad_line
};

// A busy port (WriteStatus::kBusy) gets this many retries, kReplayBusyRetryPauseNs
// apart, before the frame counts as dropped: a frame waits at most ~2 ms.
inline constexpr int kReplayBusyRetryLimit = 20;
inline constexpr std::int64_t kReplayBusyRetryPauseNs = 100'000;

struct ReplayOptions {
  ReplayTiming timing = ReplayTiming::kOriginal;
  // Non-empty: replay only the lines of this interface (the rest are counted
  // in ReplayResult::frames_filtered).
  std::string_view interface_filter{};
  BadLinePolicy bad_lines = BadLinePolicy::kStop;
  // Told "PATH:LINE: what is wrong" for each skipped line (kSkipAndCount).
  std::function<void(std::string_view)> on_bad_line{};
  // If set, the replay stops (ReplayResult::stopped) once it reads non-zero;
  // a signal handler sets it. Checked between frames and after interrupted sleeps.
  const volatile std::sig_atomic_t* stop_requested = nullptr;
};

struct ReplayResult {
  std::uint64_t frames_written = 0;
  std::uint64_t busy_retries = 0;         // kBusy answers that were retried
  std::uint64_t frames_dropped_busy = 0;  // still busy after kReplayBusyRetryLimit retries
  std::uint64_t frames_dropped_bus_off = 0;
  std::uint64_t frames_refused = 0;   // kInvalid: the port cannot send it (error frames)
  std::uint64_t frames_filtered = 0;  // another interface than interface_filter
  std::uint64_t bad_lines = 0;
  bool stopped = false;  // stop_requested ended it early
  // Empty if the log was replayed to its end (or until stopped); else the bad
  // line ("PATH:LINE: ...") or the failure ("write failed: ...", "PATH: read failed: ...").
  std::string error;
  explicit operator bool() const noexcept { return error.empty(); }
};

// Plays the reader's remaining frames onto `port`. With original timing the
// deadlines are absolute CLOCK_MONOTONIC times (clock_nanosleep
// TIMER_ABSTIME), so lateness never accumulates; if the log's time goes
// backwards, the clock restarts from that frame (as canplayer does).
ReplayResult replay_candump(CandumpReader& reader, CanPort& port, const ReplayOptions& options);

}  // namespace swarm::drivers
