#include "swarm/drivers/candump_log.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <ctime>
#include <limits>

#include "swarm/drivers/sim_can_bus.hpp"

namespace swarm::drivers {
namespace {

constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;
constexpr std::int64_t kNanosecondsPerMicrosecond = 1'000;
constexpr std::size_t kTimestampSecondsDigits = 10;  // candump's %010lu
constexpr std::size_t kTimestampFractionDigits = 6;
constexpr canid_t kErrorFrameIdBits = CAN_ERR_FLAG | CAN_ERR_MASK;

constexpr char kHexDigits[] = "0123456789ABCDEF";

static_assert(kMaxCandumpInterfaceLength >= kSimBusNameLength,
              "every simulated bus name must fit a candump line");

// 0..15 for a hex digit, 16 for anything else.
constexpr unsigned hex_value(char c) noexcept {
  if (c >= '0' && c <= '9')
    return static_cast<unsigned>(c - '0');
  if (c >= 'A' && c <= 'F')
    return static_cast<unsigned>(c - 'A' + 10);
  if (c >= 'a' && c <= 'f')
    return static_cast<unsigned>(c - 'a' + 10);
  return 16;
}
constexpr bool is_hex(char c) noexcept {
  return hex_value(c) < 16;
}
constexpr bool is_decimal(char c) noexcept {
  return c >= '0' && c <= '9';
}
constexpr bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t';
}

// A character an interface name may have: printable ASCII without blanks and
// without the characters that delimit the other fields.
constexpr bool is_interface_char(char c) noexcept {
  return c > ' ' && c < 0x7f && c != '#' && c != '(' && c != ')';
}

// Appends to a caller-owned buffer; remembers whether everything fitted.
class LineBuilder {
 public:
  explicit LineBuilder(std::span<char> out) noexcept : out_(out) {}

  void put(char c) noexcept {
    if (length_ < out_.size()) {
      out_[length_] = c;
    } else {
      overflow_ = true;
    }
    ++length_;
  }
  void put(std::string_view text) noexcept {
    for (const char c : text)
      put(c);
  }
  void put_hex_digit(unsigned value) noexcept { put(kHexDigits[value & 0xfU]); }
  void put_hex_byte(std::uint8_t byte) noexcept {
    put_hex_digit(static_cast<unsigned>(byte) >> 4U);
    put_hex_digit(byte);
  }
  // `digits` hex digits of `value`, most significant first.
  void put_hex(std::uint32_t value, int digits) noexcept {
    for (int shift = (digits - 1) * 4; shift >= 0; shift -= 4) {
      put_hex_digit(value >> static_cast<unsigned>(shift));
    }
  }
  // `value` in decimal, zero-padded to at least `min_digits`.
  void put_decimal(std::uint64_t value, std::size_t min_digits) noexcept {
    char digits[20];
    std::size_t count = 0;
    do {
      digits[count++] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value != 0);
    for (std::size_t i = count; i < min_digits; ++i)
      put('0');
    while (count > 0)
      put(digits[--count]);
  }

  [[nodiscard]] std::size_t length() const noexcept { return overflow_ ? 0 : length_; }

 private:
  std::span<char> out_;
  std::size_t length_ = 0;
  bool overflow_ = false;
};

CanFrameTokenResult token_error(CandumpParseError error, const char* message,
                                std::size_t index) noexcept {
  CanFrameTokenResult result;
  result.error = error;
  result.message = message;
  result.column = index + 1;
  return result;
}

CandumpParseResult line_error(CandumpParseError error, const char* message,
                              std::size_t index) noexcept {
  CandumpParseResult result;
  result.error = error;
  result.message = message;
  result.column = index + 1;
  return result;
}

// Parses the optional "_X" after 8 bytes (data or remote length) at `pos`.
// Returns false with `error` set if it is malformed.
bool parse_len8_dlc(std::string_view token, std::size_t& pos, can_frame& frame,
                    CanFrameTokenResult& error) noexcept {
  if (pos >= token.size() || token[pos] != '_')
    return true;
  if (frame.can_dlc != CAN_MAX_DLEN) {
    error = token_error(CandumpParseError::kBadLen8Dlc,
                        "'_' (len8_dlc) may only follow 8 data bytes", pos);
    return false;
  }
  const unsigned dlc = pos + 1 < token.size() ? hex_value(token[pos + 1]) : 16;
  if (dlc <= CAN_MAX_DLEN || dlc > CAN_MAX_RAW_DLC) {
    error = token_error(CandumpParseError::kBadLen8Dlc,
                        "len8_dlc after '_' must be one hex digit 9..F", pos + 1);
    return false;
  }
  frame.len8_dlc = static_cast<std::uint8_t>(dlc);
  pos += 2;
  return true;
}

}  // namespace

const char* candump_format_problem(const can_frame& frame, std::int64_t timestamp_ns,
                                   std::string_view interface) noexcept {
  if (frame.can_dlc > CAN_MAX_DLEN)
    return "data length (can_dlc) above 8";
  if (timestamp_ns < 0)
    return "timestamp before 1970 (negative)";
  if (interface.empty())
    return "empty interface name";
  if (interface.size() > kMaxCandumpInterfaceLength)
    return "interface name too long";
  for (const char c : interface) {
    if (!is_interface_char(c))
      return "interface name has a blank, '#', '(', ')' or a control character";
  }
  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    if ((frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) {
      return "error frame with the extended or remote flag";
    }
  } else if ((frame.can_id & CAN_EFF_FLAG) == 0 && (frame.can_id & CAN_EFF_MASK) > CAN_SFF_MASK) {
    return "standard frame with id bits above 7FF";
  }
  return nullptr;
}

std::size_t format_candump_line(const can_frame& frame, std::int64_t timestamp_ns,
                                std::string_view interface, std::span<char> out) noexcept {
  if (candump_format_problem(frame, timestamp_ns, interface) != nullptr)
    return 0;
  LineBuilder line(out);
  const auto ns = static_cast<std::uint64_t>(timestamp_ns);
  constexpr auto kPerSecond = static_cast<std::uint64_t>(kNanosecondsPerSecond);
  constexpr auto kPerMicrosecond = static_cast<std::uint64_t>(kNanosecondsPerMicrosecond);
  line.put('(');
  line.put_decimal(ns / kPerSecond, kTimestampSecondsDigits);
  line.put('.');
  line.put_decimal(ns % kPerSecond / kPerMicrosecond, kTimestampFractionDigits);
  line.put(") ");
  line.put(interface);
  line.put(' ');

  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    line.put_hex(frame.can_id & kErrorFrameIdBits, 8);
  } else if ((frame.can_id & CAN_EFF_FLAG) != 0) {
    line.put_hex(frame.can_id & CAN_EFF_MASK, 8);
  } else {
    line.put_hex(frame.can_id & CAN_SFF_MASK, 3);
  }
  line.put('#');
  const bool raw_dlc = frame.can_dlc == CAN_MAX_DLEN && frame.len8_dlc > CAN_MAX_DLEN &&
                       frame.len8_dlc <= CAN_MAX_RAW_DLC;
  if ((frame.can_id & CAN_RTR_FLAG) != 0) {
    line.put('R');
    if (frame.can_dlc != 0)
      line.put(static_cast<char>('0' + frame.can_dlc));
  } else {
    for (std::size_t i = 0; i < frame.can_dlc; ++i)
      line.put_hex_byte(frame.data[i]);
  }
  if (raw_dlc) {
    line.put('_');
    line.put_hex_digit(frame.len8_dlc);
  }
  return line.length();
}

CanFrameTokenResult parse_can_frame_token(std::string_view token) noexcept {
  const std::size_t hash = token.find('#');
  if (hash == std::string_view::npos) {
    return token_error(CandumpParseError::kBadId, "frame needs '#' after the id (ID#DATA)",
                       token.size());
  }
  for (std::size_t i = 0; i < hash; ++i) {
    if (!is_hex(token[i]))
      return token_error(CandumpParseError::kNotHex, "id is not hex", i);
  }
  if (hash != 3 && hash != 8) {
    return token_error(CandumpParseError::kBadId,
                       "id must have 3 (standard) or 8 (extended) hex digits", 0);
  }
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < hash; ++i)
    id = id << 4U | hex_value(token[i]);

  can_frame frame{};
  if (hash == 3) {
    if (id > CAN_SFF_MASK) {
      return token_error(CandumpParseError::kIdOutOfRange, "standard id above 7FF", 0);
    }
    frame.can_id = id;
  } else if ((id & ~kErrorFrameIdBits) != 0) {
    return token_error(CandumpParseError::kIdOutOfRange,
                       "8-digit id above 1FFFFFFF (error frames: 2xxxxxxx)", 0);
  } else if ((id & CAN_ERR_FLAG) != 0) {
    frame.can_id = id;  // an error frame: CAN_ERR_FLAG and the error classes
  } else {
    frame.can_id = id | CAN_EFF_FLAG;
  }

  std::size_t pos = hash + 1;
  CanFrameTokenResult result;
  if (pos < token.size() && (token[pos] == 'R' || token[pos] == 'r')) {
    if ((frame.can_id & CAN_ERR_FLAG) != 0) {
      return token_error(CandumpParseError::kBadRemoteFrame,
                         "an error frame cannot be a remote frame", pos);
    }
    frame.can_id |= CAN_RTR_FLAG;
    ++pos;
    if (pos < token.size()) {
      const char length = token[pos];
      if (length < '0' || length > '8') {
        return token_error(CandumpParseError::kBadRemoteFrame,
                           "remote frame length after 'R' must be one digit 0..8", pos);
      }
      frame.can_dlc = static_cast<std::uint8_t>(length - '0');
      ++pos;
    }
  } else if (pos < token.size() && token[pos] == '#') {
    return token_error(CandumpParseError::kUnsupportedFormat,
                       "CAN FD frames (ID##...) are not supported: classic CAN only", pos);
  } else {
    std::uint8_t bytes = 0;
    while (pos < token.size() && token[pos] != '_') {
      if (token[pos] == '.') {
        if (bytes == 0 || pos + 1 >= token.size() || !is_hex(token[pos + 1])) {
          return token_error(CandumpParseError::kBadSeparator,
                             "'.' may only stand between two data bytes", pos);
        }
        ++pos;
      }
      if (!is_hex(token[pos])) {
        return token_error(CandumpParseError::kNotHex, "data is not hex", pos);
      }
      if (pos + 1 >= token.size() || token[pos + 1] == '.' || token[pos + 1] == '_') {
        return token_error(CandumpParseError::kOddDigitCount,
                           "odd number of hex digits: a data byte needs two", pos);
      }
      if (!is_hex(token[pos + 1])) {
        return token_error(CandumpParseError::kNotHex, "data is not hex", pos + 1);
      }
      if (bytes == CAN_MAX_DLEN) {
        return token_error(CandumpParseError::kTooManyDataBytes,
                           "more than 8 data bytes (CAN FD is not supported)", pos);
      }
      frame.data[bytes++] =
          static_cast<std::uint8_t>(hex_value(token[pos]) << 4U | hex_value(token[pos + 1]));
      pos += 2;
    }
    frame.can_dlc = bytes;
  }
  if (!parse_len8_dlc(token, pos, frame, result))
    return result;
  if (pos < token.size()) {
    return token_error(CandumpParseError::kTrailingGarbage, "unexpected text after the frame", pos);
  }
  result.frame = frame;
  return result;
}

CandumpParseResult parse_candump_line(std::string_view line) noexcept {
  if (line.empty() || line[0] != '(') {
    return line_error(CandumpParseError::kMissingTimestamp,
                      "a line starts with '(' and the timestamp", 0);
  }
  // "(SECONDS.UUUUUU)"
  std::size_t pos = 1;
  std::int64_t seconds = 0;
  const std::size_t seconds_begin = pos;
  while (pos < line.size() && is_decimal(line[pos])) {
    if (seconds > std::numeric_limits<std::int64_t>::max() / kNanosecondsPerSecond / 10) {
      return line_error(CandumpParseError::kBadTimestamp, "timestamp too large", seconds_begin);
    }
    seconds = seconds * 10 + (line[pos] - '0');
    ++pos;
  }
  if (pos == seconds_begin) {
    return line_error(CandumpParseError::kBadTimestamp, "timestamp needs seconds after '('", pos);
  }
  if (pos >= line.size() || line[pos] != '.') {
    return line_error(CandumpParseError::kBadTimestamp,
                      "timestamp needs '.' and 6 digits of microseconds", pos);
  }
  ++pos;
  std::int64_t microseconds = 0;
  const std::size_t fraction_begin = pos;
  while (pos < line.size() && is_decimal(line[pos]) &&
         pos - fraction_begin < kTimestampFractionDigits) {
    microseconds = microseconds * 10 + (line[pos] - '0');
    ++pos;
  }
  if (pos - fraction_begin < kTimestampFractionDigits) {
    return line_error(CandumpParseError::kBadTimestamp,
                      "timestamp needs exactly 6 digits of microseconds", pos);
  }
  if (pos < line.size() && is_decimal(line[pos])) {
    return line_error(CandumpParseError::kBadTimestamp,
                      "timestamp has more than 6 digits of microseconds", pos);
  }
  if (pos >= line.size() || line[pos] != ')') {
    return line_error(CandumpParseError::kBadTimestamp, "timestamp must end with ')'", pos);
  }
  ++pos;
  if (seconds > std::numeric_limits<std::int64_t>::max() / kNanosecondsPerSecond ||
      microseconds * kNanosecondsPerMicrosecond >
          std::numeric_limits<std::int64_t>::max() - seconds * kNanosecondsPerSecond) {
    return line_error(CandumpParseError::kBadTimestamp, "timestamp too large", seconds_begin);
  }
  const std::int64_t timestamp_ns =
      seconds * kNanosecondsPerSecond + microseconds * kNanosecondsPerMicrosecond;

  // Blanks, then the interface.
  if (pos >= line.size() || !is_blank(line[pos])) {
    return line_error(CandumpParseError::kMissingInterface,
                      "expected a blank and the interface after the timestamp", pos);
  }
  while (pos < line.size() && is_blank(line[pos]))
    ++pos;
  const std::size_t interface_begin = pos;
  while (pos < line.size() && !is_blank(line[pos])) {
    if (line[pos] == '#') {
      return line_error(CandumpParseError::kBadInterface,
                        "interface name has '#' (is the interface missing?)", pos);
    }
    if (!is_interface_char(line[pos])) {
      return line_error(CandumpParseError::kBadInterface,
                        "interface name has a character that is not allowed", pos);
    }
    ++pos;
  }
  if (pos == interface_begin) {
    return line_error(CandumpParseError::kMissingInterface, "interface missing after the timestamp",
                      pos);
  }
  if (pos - interface_begin > kMaxCandumpInterfaceLength) {
    return line_error(CandumpParseError::kBadInterface, "interface name longer than 48 characters",
                      interface_begin);
  }
  const std::string_view interface = line.substr(interface_begin, pos - interface_begin);

  // Blanks, then the frame.
  while (pos < line.size() && is_blank(line[pos]))
    ++pos;
  const std::size_t frame_begin = pos;
  while (pos < line.size() && !is_blank(line[pos]))
    ++pos;
  if (pos == frame_begin) {
    return line_error(CandumpParseError::kMissingFrame, "frame missing after the interface", pos);
  }
  const CanFrameTokenResult frame =
      parse_can_frame_token(line.substr(frame_begin, pos - frame_begin));
  if (!frame)
    return line_error(frame.error, frame.message, frame_begin + frame.column - 1);

  // Optionally candump -x's direction marker; nothing else.
  while (pos < line.size() && is_blank(line[pos]))
    ++pos;
  char direction = '\0';
  if (pos < line.size() && (line[pos] == 'T' || line[pos] == 'R') &&
      (pos + 1 == line.size() || is_blank(line[pos + 1]))) {
    direction = line[pos];
    ++pos;
    while (pos < line.size() && is_blank(line[pos]))
      ++pos;
  }
  if (pos < line.size()) {
    return line_error(CandumpParseError::kTrailingGarbage, "unexpected text after the frame", pos);
  }

  CandumpParseResult result;
  result.frame = frame.frame;
  result.timestamp_ns = timestamp_ns;
  result.interface = interface;
  result.direction = direction;
  return result;
}

// --- CandumpWriter ----------------------------------------------------------

CandumpWriter::~CandumpWriter() {
  if (file_ != nullptr)
    std::fclose(file_);
}

void CandumpWriter::set_message(const char* format, ...) noexcept {
  va_list arguments;
  va_start(arguments, format);
  const int length = std::vsnprintf(message_, sizeof message_, format, arguments);
  va_end(arguments);
  message_length_ =
      length < 0 ? 0 : std::min(static_cast<std::size_t>(length), sizeof message_ - 1);
}

void CandumpWriter::fail(const char* what, int error_number) noexcept {
  if (!failed_)
    set_message("%s: %s: %s", path_.c_str(), what, std::strerror(error_number));
  failed_ = true;
}

bool CandumpWriter::open(const std::string& path) {
  if (file_ != nullptr)
    std::fclose(file_);
  path_ = path;
  failed_ = false;
  frames_written_ = 0;
  message_length_ = 0;
  file_ = std::fopen(path.c_str(), "we");
  if (file_ == nullptr) {
    set_message("%s: cannot open for writing: %s", path.c_str(), std::strerror(errno));
    return false;
  }
  return true;
}

CandumpWriteStatus CandumpWriter::write(const can_frame& frame, std::int64_t timestamp_ns,
                                        std::string_view interface) noexcept {
  if (file_ == nullptr || failed_) {
    if (!failed_)
      set_message("%s: not open", path_.c_str());
    return CandumpWriteStatus::kFailed;
  }
  if (const char* problem = candump_format_problem(frame, timestamp_ns, interface)) {
    set_message("%s: frame %llu cannot be written: %s", path_.c_str(),
                static_cast<unsigned long long>(frames_written_) + 1ULL, problem);
    return CandumpWriteStatus::kUnformattable;
  }
  char line[kCandumpLineCapacity + 1];
  const std::size_t length = format_candump_line(frame, timestamp_ns, interface, line);
  line[length] = '\n';
  if (std::fwrite(line, 1, length + 1, file_) != length + 1) {
    fail("write failed", errno);
    return CandumpWriteStatus::kFailed;
  }
  ++frames_written_;
  return CandumpWriteStatus::kWritten;
}

bool CandumpWriter::flush() noexcept {
  if (file_ == nullptr || failed_)
    return false;
  if (std::fflush(file_) != 0) {
    fail("write failed", errno);
    return false;
  }
  return true;
}

bool CandumpWriter::close() noexcept {
  if (file_ == nullptr)
    return !failed_;
  const bool flushed = std::fflush(file_) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(file_) == 0;
  const int close_errno = errno;
  file_ = nullptr;
  if (!flushed)
    fail("write failed", flush_errno);
  if (!closed)
    fail("close failed", close_errno);
  return !failed_;
}

// --- CandumpReader ----------------------------------------------------------

CandumpReader::~CandumpReader() {
  if (fd_ >= 0)
    ::close(fd_);
}

void CandumpReader::set_message(const char* format, ...) noexcept {
  va_list arguments;
  va_start(arguments, format);
  const int length = std::vsnprintf(message_, sizeof message_, format, arguments);
  va_end(arguments);
  message_length_ =
      length < 0 ? 0 : std::min(static_cast<std::size_t>(length), sizeof message_ - 1);
}

bool CandumpReader::open(const std::string& path) {
  if (fd_ >= 0)
    ::close(fd_);
  path_ = path;
  begin_ = end_ = 0;
  end_of_file_ = failed_ = false;
  line_number_ = 0;
  frames_read_ = bad_lines_ = 0;
  message_length_ = 0;
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    set_message("%s:0: cannot open: %s", path.c_str(), std::strerror(errno));
    return false;
  }
  if (!buffer_)
    buffer_ = std::make_unique<char[]>(kBufferSize);
  return true;
}

bool CandumpReader::next_line(std::string_view& line, bool& too_long) noexcept {
  too_long = false;
  for (;;) {
    const char* begin = buffer_.get() + begin_;
    const std::size_t available = end_ - begin_;
    if (const void* newline = std::memchr(begin, '\n', available)) {
      const auto length = static_cast<std::size_t>(static_cast<const char*>(newline) - begin);
      line = {begin, length};
      begin_ += length + 1;
      ++line_number_;
      too_long = length > kMaxCandumpReadLineLength;
      return true;
    }
    if (available > kMaxCandumpReadLineLength) {
      // Too long: report it once and throw the rest of the line away.
      too_long = true;
      ++line_number_;
      begin_ = end_ = 0;
      for (;;) {
        if (end_of_file_)
          return true;
        const ssize_t got = ::read(fd_, buffer_.get(), kBufferSize);
        if (got < 0 && errno == EINTR)
          continue;
        if (got < 0) {
          failed_ = true;
          set_message("%s:%zu: read failed: %s", path_.c_str(), line_number_, std::strerror(errno));
          return false;
        }
        if (got == 0) {
          end_of_file_ = true;
          return true;
        }
        const auto size = static_cast<std::size_t>(got);
        if (const void* newline = std::memchr(buffer_.get(), '\n', size)) {
          begin_ = static_cast<std::size_t>(static_cast<const char*>(newline) - buffer_.get()) + 1;
          end_ = size;
          return true;
        }
      }
    }
    if (end_of_file_) {
      if (available == 0)
        return false;
      line = {begin, available};  // the last line has no newline
      begin_ = end_;
      ++line_number_;
      return true;
    }
    if (begin_ > 0) {
      std::memmove(buffer_.get(), begin, available);
      begin_ = 0;
      end_ = available;
    }
    const ssize_t got = ::read(fd_, buffer_.get() + end_, kBufferSize - end_);
    if (got < 0 && errno == EINTR)
      continue;
    if (got < 0) {
      failed_ = true;
      set_message("%s:%zu: read failed: %s", path_.c_str(), line_number_ + 1, std::strerror(errno));
      return false;
    }
    if (got == 0) {
      end_of_file_ = true;
    } else {
      end_ += static_cast<std::size_t>(got);
    }
  }
}

CandumpReadStatus CandumpReader::next(Record& out) noexcept {
  if (fd_ < 0 || failed_) {
    if (fd_ < 0 && message_length_ == 0)
      set_message("%s: not open", path_.c_str());
    return CandumpReadStatus::kFailed;
  }
  for (;;) {
    std::string_view line;
    bool too_long = false;
    if (!next_line(line, too_long))
      return failed_ ? CandumpReadStatus::kFailed : CandumpReadStatus::kEnd;
    if (too_long) {
      ++bad_lines_;
      set_message("%s:%zu: line longer than %zu characters", path_.c_str(), line_number_,
                  kMaxCandumpReadLineLength);
      return CandumpReadStatus::kBadLine;
    }
    if (!line.empty() && line.back() == '\r')
      line.remove_suffix(1);
    std::size_t first = 0;
    while (first < line.size() && is_blank(line[first]))
      ++first;
    if (first == line.size() || line[first] == '#')
      continue;  // a comment

    const CandumpParseResult parsed = parse_candump_line(line);
    if (!parsed) {
      ++bad_lines_;
      set_message("%s:%zu: %s (column %zu)", path_.c_str(), line_number_, parsed.message,
                  parsed.column);
      return CandumpReadStatus::kBadLine;
    }
    out.frame = parsed.frame;
    out.timestamp_ns = parsed.timestamp_ns;
    out.interface = parsed.interface;
    out.direction = parsed.direction;
    out.line = line_number_;
    ++frames_read_;
    return CandumpReadStatus::kFrame;
  }
}

// --- replay -----------------------------------------------------------------

namespace {

std::int64_t monotonic_now_ns() noexcept {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * kNanosecondsPerSecond + now.tv_nsec;
}

timespec to_timespec(std::int64_t ns) noexcept {
  timespec result{};
  result.tv_sec = static_cast<time_t>(ns / kNanosecondsPerSecond);
  result.tv_nsec = static_cast<long>(ns % kNanosecondsPerSecond);
  return result;
}

std::int64_t saturating_add(std::int64_t a, std::int64_t b) noexcept {
  if (b > 0 && a > std::numeric_limits<std::int64_t>::max() - b) {
    return std::numeric_limits<std::int64_t>::max();
  }
  return a + b;
}

constexpr std::int64_t kReplayStopCheckNs = 50'000'000;

bool stop_requested(const ReplayOptions& options) noexcept {
  return options.stop_requested != nullptr && *options.stop_requested != 0;
}

// Sleeps until `deadline_ns` on CLOCK_MONOTONIC. False if a stop was
// requested. It sleeps in slices of at most kReplayStopCheckNs, so that a
// stop that lands between a check and the sleep (no EINTR then) still ends
// a long gap in the log within that time.
bool sleep_until(std::int64_t deadline_ns, const ReplayOptions& options) noexcept {
  for (;;) {
    if (stop_requested(options))
      return false;
    const std::int64_t now = monotonic_now_ns();
    if (now >= deadline_ns)
      return true;
    const timespec slice = to_timespec(std::min(deadline_ns, now + kReplayStopCheckNs));
    const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &slice, nullptr);
    if (rc != 0 && rc != EINTR)
      return true;  // cannot sleep: write now rather than never
  }
}

void pause_for_busy_port() noexcept {
  const timespec pause = to_timespec(kReplayBusyRetryPauseNs);
  clock_nanosleep(CLOCK_MONOTONIC, 0, &pause, nullptr);
}

}  // namespace

ReplayResult replay_candump(CandumpReader& reader, CanPort& port, const ReplayOptions& options) {
  ReplayResult result;
  bool started = false;
  std::int64_t log_base_ns = 0;    // log time that maps to clock_base_ns
  std::int64_t clock_base_ns = 0;  // CLOCK_MONOTONIC
  std::int64_t previous_log_ns = 0;
  std::int64_t previous_deadline_ns = 0;

  for (;;) {
    if (stop_requested(options)) {
      result.stopped = true;
      return result;
    }
    CandumpReader::Record record;
    const auto status = reader.next(record);
    if (status == CandumpReadStatus::kEnd)
      return result;
    if (status == CandumpReadStatus::kFailed) {
      result.error = reader.error();
      return result;
    }
    if (status == CandumpReadStatus::kBadLine) {
      ++result.bad_lines;
      if (options.bad_lines == BadLinePolicy::kStop) {
        result.error = reader.error();
        return result;
      }
      if (options.on_bad_line)
        options.on_bad_line(reader.error());
      continue;
    }
    if (!options.interface_filter.empty() && record.interface != options.interface_filter) {
      ++result.frames_filtered;
      continue;
    }

    if (options.timing == ReplayTiming::kOriginal) {
      if (!started) {
        started = true;
        log_base_ns = record.timestamp_ns;
        clock_base_ns = monotonic_now_ns();
      } else if (record.timestamp_ns < previous_log_ns) {
        // The log's time went backwards (two captures in one file): restart
        // the clock so that this frame is due with the previous one.
        log_base_ns = record.timestamp_ns;
        clock_base_ns = previous_deadline_ns;
      }
      const std::int64_t deadline =
          saturating_add(clock_base_ns, record.timestamp_ns - log_base_ns);
      previous_log_ns = record.timestamp_ns;
      previous_deadline_ns = deadline;
      if (!sleep_until(deadline, options)) {
        result.stopped = true;
        return result;
      }
    }

    if (stop_requested(options)) {
      result.stopped = true;
      return result;
    }
    WriteStatus written = port.write(record.frame);
    for (int retry = 0; written == WriteStatus::kBusy && retry < kReplayBusyRetryLimit; ++retry) {
      ++result.busy_retries;
      pause_for_busy_port();
      written = port.write(record.frame);
    }
    switch (written) {
      case WriteStatus::kSent:
        ++result.frames_written;
        break;
      case WriteStatus::kBusy:
        ++result.frames_dropped_busy;
        break;
      case WriteStatus::kBusOff:
        ++result.frames_dropped_bus_off;
        break;
      case WriteStatus::kInvalid:
        ++result.frames_refused;
        break;
      case WriteStatus::kFailed:
        result.error = reader.path() + ":" + std::to_string(record.line) +
                       ": write failed: " + std::strerror(port.last_errno());
        return result;
    }
  }
}

}  // namespace swarm::drivers
