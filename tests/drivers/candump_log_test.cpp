#include "swarm/drivers/candump_log.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "allocation_counter.hpp"

namespace swarm::drivers {
namespace {

can_frame make_frame(canid_t id, std::initializer_list<std::uint8_t> data) {
  can_frame frame{};
  frame.can_id = id;
  for (const std::uint8_t byte : data)
    frame.data[frame.can_dlc++] = byte;
  return frame;
}

can_frame make_remote(canid_t id, std::uint8_t length) {
  can_frame frame{};
  frame.can_id = id | CAN_RTR_FLAG;
  frame.can_dlc = length;
  return frame;
}

// Equal as the wire sees them: id and flags, length, raw DLC, the data bytes
// within the length (a remote frame has none).
bool same_frame(const can_frame& a, const can_frame& b) {
  if (a.can_id != b.can_id || a.can_dlc != b.can_dlc || a.len8_dlc != b.len8_dlc)
    return false;
  if ((a.can_id & CAN_RTR_FLAG) != 0)
    return true;
  return std::memcmp(a.data, b.data, a.can_dlc) == 0;
}

std::string format(const can_frame& frame, std::int64_t timestamp_ns,
                   std::string_view interface = "vcan0") {
  std::array<char, kCandumpLineCapacity> line{};
  const std::size_t length = format_candump_line(frame, timestamp_ns, interface, line);
  return {line.data(), length};
}

constexpr std::int64_t kTimestamp = 1436509052'249713'000;  // (1436509052.249713)

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "candump_log_test_" + std::to_string(::getpid()) + "_" + name;
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// --- format --------------------------------------------------------------------

TEST(CandumpFormat, WritesWhatCandumpWrites) {
  EXPECT_EQ(format(make_frame(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88}), kTimestamp),
            "(1436509052.249713) vcan0 123#1122334455667788");
  EXPECT_EQ(format(make_frame(0x1F334455 | CAN_EFF_FLAG, {0xde, 0xad}), kTimestamp),
            "(1436509052.249713) vcan0 1F334455#DEAD");
  EXPECT_EQ(format(make_frame(0x5 | CAN_EFF_FLAG, {}), kTimestamp),
            "(1436509052.249713) vcan0 00000005#");
  EXPECT_EQ(format(make_frame(0x00A, {}), 0), "(0000000000.000000) vcan0 00A#");
  EXPECT_EQ(format(make_remote(0x7FF, 0), kTimestamp), "(1436509052.249713) vcan0 7FF#R");
  EXPECT_EQ(format(make_remote(0x0A1, 4), kTimestamp), "(1436509052.249713) vcan0 0A1#R4");
  EXPECT_EQ(format(make_remote(0x12345678 | CAN_EFF_FLAG, 8), kTimestamp),
            "(1436509052.249713) vcan0 12345678#R8");
  EXPECT_EQ(format(make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}), kTimestamp),
            "(1436509052.249713) vcan0 20000040#0000000000000000");
  // Sub-microsecond digits are cut, as the kernel's timeval is.
  EXPECT_EQ(format(make_frame(0x100, {1}), 1'000'000'999'999, "sim_bus-7"),
            "(0000001000.000999) sim_bus-7 100#01");
  can_frame raw_dlc = make_frame(0x001, {1, 2, 3, 4, 5, 6, 7, 8});
  raw_dlc.len8_dlc = 0xE;
  EXPECT_EQ(format(raw_dlc, kTimestamp), "(1436509052.249713) vcan0 001#0102030405060708_E");
  raw_dlc.can_dlc = 7;  // len8_dlc means something only with 8 bytes: not written
  EXPECT_EQ(format(raw_dlc, kTimestamp), "(1436509052.249713) vcan0 001#01020304050607");
}

TEST(CandumpFormat, ReturnsZeroWhenTheBufferIsTooSmall) {
  const can_frame frame = make_frame(0x123, {1, 2, 3});
  const std::string full = format(frame, kTimestamp);
  ASSERT_FALSE(full.empty());
  std::array<char, kCandumpLineCapacity> line{};
  for (std::size_t size = 0; size < full.size(); ++size) {
    EXPECT_EQ(format_candump_line(frame, kTimestamp, "vcan0", std::span(line.data(), size)), 0U)
        << size;
  }
  EXPECT_EQ(format_candump_line(frame, kTimestamp, "vcan0", std::span(line.data(), full.size())),
            full.size());
}

TEST(CandumpFormat, TheCapacityHoldsTheLongestLine) {
  can_frame frame = make_frame(0x1FFFFFFF | CAN_EFF_FLAG, {1, 2, 3, 4, 5, 6, 7, 8});
  frame.len8_dlc = 0xF;
  const std::string interface(kMaxCandumpInterfaceLength, 'i');
  const std::string line = format(frame, std::numeric_limits<std::int64_t>::max(), interface);
  EXPECT_EQ(line.size(), kCandumpLineCapacity);
  const CandumpParseResult parsed = parse_candump_line(line);
  ASSERT_TRUE(parsed) << parsed.message;
  EXPECT_EQ(parsed.timestamp_ns, std::numeric_limits<std::int64_t>::max() / 1000 * 1000);
}

TEST(CandumpFormat, RefusesWhatWouldNotParseBack) {
  std::array<char, kCandumpLineCapacity> line{};
  can_frame too_long = make_frame(0x123, {});
  too_long.can_dlc = 9;
  EXPECT_EQ(format_candump_line(too_long, kTimestamp, "vcan0", line), 0U);
  EXPECT_STREQ(candump_format_problem(too_long, kTimestamp, "vcan0"),
               "data length (can_dlc) above 8");
  const can_frame good = make_frame(0x123, {1});
  EXPECT_EQ(format_candump_line(good, -1, "vcan0", line), 0U);
  EXPECT_NE(candump_format_problem(good, -1, "vcan0"), nullptr);
  for (const std::string_view interface :
       {std::string_view{}, std::string_view{"can 0"}, std::string_view{"can#0"},
        std::string_view{"(can0)"}, std::string_view{"can\x01"},
        std::string_view{"a234567890123456789012345678901234567890123456789"}}) {
    EXPECT_EQ(format_candump_line(good, kTimestamp, interface, line), 0U) << interface;
    EXPECT_NE(candump_format_problem(good, kTimestamp, interface), nullptr) << interface;
  }
  EXPECT_EQ(format_candump_line(make_frame(0x800, {}), kTimestamp, "vcan0", line), 0U);
  EXPECT_EQ(format_candump_line(make_frame(CAN_ERR_FLAG | CAN_RTR_FLAG | 4, {}), kTimestamp,
                                "vcan0", line),
            0U);
  EXPECT_EQ(format_candump_line(make_frame(CAN_ERR_FLAG | CAN_EFF_FLAG | 4, {}), kTimestamp,
                                "vcan0", line),
            0U);
  EXPECT_EQ(candump_format_problem(good, kTimestamp, "vcan0"), nullptr);
}

// --- round trip ----------------------------------------------------------------

TEST(CandumpRoundTrip, EveryKindOfFrameAndEveryLength) {
  std::vector<can_frame> frames;
  const std::array<std::uint8_t, 8> bytes{0x00, 0xff, 0x5a, 0xa5, 0x01, 0x80, 0x7f, 0x10};
  for (const canid_t id : {canid_t{0x000}, canid_t{0x123}, canid_t{0x7FF},
                           canid_t{0x000 | CAN_EFF_FLAG}, canid_t{0x7FF | CAN_EFF_FLAG},
                           canid_t{0x12345678 | CAN_EFF_FLAG}, canid_t{0x1FFFFFFF | CAN_EFF_FLAG},
                           canid_t{CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_BUSERROR}}) {
    for (std::uint8_t length = 0; length <= CAN_MAX_DLEN; ++length) {
      can_frame frame{};
      frame.can_id = id;
      frame.can_dlc = length;
      std::memcpy(frame.data, bytes.data(), length);
      frames.push_back(frame);
      if ((id & CAN_ERR_FLAG) == 0)
        frames.push_back(make_remote(id, length));
    }
  }
  can_frame raw_dlc = make_frame(0x321, {1, 2, 3, 4, 5, 6, 7, 8});
  for (std::uint8_t dlc = 9; dlc <= CAN_MAX_RAW_DLC; ++dlc) {
    raw_dlc.len8_dlc = dlc;
    frames.push_back(raw_dlc);
  }
  can_frame remote_raw_dlc = make_remote(0x321, 8);
  remote_raw_dlc.len8_dlc = 0x9;
  frames.push_back(remote_raw_dlc);

  std::int64_t timestamp = kTimestamp;
  for (const can_frame& frame : frames) {
    timestamp += 1'234'000;
    const std::string line = format(frame, timestamp, "can0");
    ASSERT_FALSE(line.empty());
    const CandumpParseResult parsed = parse_candump_line(line);
    ASSERT_TRUE(parsed) << line << ": " << parsed.message << " at " << parsed.column;
    EXPECT_TRUE(same_frame(parsed.frame, frame)) << line;
    EXPECT_EQ(parsed.timestamp_ns, timestamp) << line;
    EXPECT_EQ(parsed.interface, "can0");
    EXPECT_EQ(parsed.direction, '\0');
  }
}

// --- parse ---------------------------------------------------------------------

TEST(CandumpParse, ReadsTheVariantsCanUtilsAccepts) {
  const auto parse = [](std::string_view line) {
    const CandumpParseResult parsed = parse_candump_line(line);
    EXPECT_TRUE(parsed) << line << ": " << parsed.message << " at column " << parsed.column;
    return parsed;
  };
  // cansend's '.' separators, lowercase hex, 'r'.
  auto parsed = parse("(1436509052.249713) vcan0 123#11.22.33.44.55.66.77.88");
  EXPECT_TRUE(same_frame(parsed.frame,
                         make_frame(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88})));
  parsed = parse("(1436509052.249713) vcan0 123#11.2233.44556677.88");
  EXPECT_EQ(parsed.frame.can_dlc, 8);
  parsed = parse("(1436509052.249713) vcan0 1abcdef0#aa.bb");
  EXPECT_TRUE(same_frame(parsed.frame, make_frame(0x1ABCDEF0 | CAN_EFF_FLAG, {0xaa, 0xbb})));
  parsed = parse("(1436509052.249713) vcan0 7a1#r");
  EXPECT_TRUE(same_frame(parsed.frame, make_remote(0x7A1, 0)));
  parsed = parse("(1436509052.249713) vcan0 7a1#R0");
  EXPECT_TRUE(same_frame(parsed.frame, make_remote(0x7A1, 0)));
  // Seconds without candump's zero padding (asc2log writes them so), tabs and
  // runs of blanks (canplayer's sscanf takes them), candump -x's direction.
  parsed = parse("(0.000001)\tcan1   100#  ");
  EXPECT_EQ(parsed.timestamp_ns, 1000);
  EXPECT_EQ(parsed.interface, "can1");
  parsed = parse("(1436509052.249713) vcan0 123#01 T");
  EXPECT_EQ(parsed.direction, 'T');
  parsed = parse("(1436509052.249713) vcan0 123#01 R");
  EXPECT_EQ(parsed.direction, 'R');
  // An error frame: the error flag comes from the 8 digits, no extended flag.
  parsed = parse("(1436509052.249713) vcan0 20000040#0000000000000000");
  EXPECT_EQ(parsed.frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  EXPECT_EQ(parsed.frame.can_dlc, 8);
  // An extended id that fits 11 bits stays extended.
  parsed = parse("(1436509052.249713) vcan0 00000123#");
  EXPECT_EQ(parsed.frame.can_id, 0x123U | CAN_EFF_FLAG);
}

struct BadLine {
  const char* line;
  CandumpParseError error;
  std::size_t column;
};

TEST(CandumpParse, RejectsEveryKindOfMalformedLine) {
  using E = CandumpParseError;
  const BadLine cases[] = {
      {"", E::kMissingTimestamp, 1},
      {"1436509052.249713 vcan0 123#00", E::kMissingTimestamp, 1},
      {" (1436509052.249713) vcan0 123#00", E::kMissingTimestamp, 1},
      {"(.249713) vcan0 123#00", E::kBadTimestamp, 2},
      {"(1436509052) vcan0 123#00", E::kBadTimestamp, 12},
      {"(1436509052.24971) vcan0 123#00", E::kBadTimestamp, 18},
      {"(1436509052.2497130) vcan0 123#00", E::kBadTimestamp, 19},
      {"(1436509052.24x713) vcan0 123#00", E::kBadTimestamp, 15},
      {"(1436509052.249713 vcan0 123#00", E::kBadTimestamp, 19},
      {"(14365x9052.249713) vcan0 123#00", E::kBadTimestamp, 7},
      {"(-1.000000) vcan0 123#00", E::kBadTimestamp, 2},
      {"(99999999999999999999.000000) vcan0 123#00", E::kBadTimestamp, 2},
      {"(9223372036.854776) vcan0 123#00", E::kBadTimestamp, 2},
      {"(1436509052.249713)", E::kMissingInterface, 20},
      {"(1436509052.249713)vcan0 123#00", E::kMissingInterface, 20},
      {"(1436509052.249713)   ", E::kMissingInterface, 23},
      {"(1436509052.249713) 123#00", E::kBadInterface, 24},
      {"(1436509052.249713) vc(an0 123#00", E::kBadInterface, 23},
      {"(1436509052.249713) vcan\x7f 123#00", E::kBadInterface, 25},
      {"(1436509052.249713) a234567890123456789012345678901234567890123456789 123#00",
       E::kBadInterface, 21},
      {"(1436509052.249713) vcan0", E::kMissingFrame, 26},
      {"(1436509052.249713) vcan0 \t ", E::kMissingFrame, 29},
      {"(1436509052.249713) vcan0 12#00", E::kBadId, 27},
      {"(1436509052.249713) vcan0 1234#00", E::kBadId, 27},
      {"(1436509052.249713) vcan0 123456789#00", E::kBadId, 27},
      {"(1436509052.249713) vcan0 12345#80:00:11223344#00", E::kBadId, 27},
      {"(1436509052.249713) vcan0 #00", E::kBadId, 27},
      {"(1436509052.249713) vcan0 12300", E::kBadId, 32},
      {"(1436509052.249713) vcan0 1G3#00", E::kNotHex, 28},
      {"(1436509052.249713) vcan0 800#00", E::kIdOutOfRange, 27},
      {"(1436509052.249713) vcan0 40000000#00", E::kIdOutOfRange, 27},
      {"(1436509052.249713) vcan0 80000123#00", E::kIdOutOfRange, 27},
      {"(1436509052.249713) vcan0 123#0G", E::kNotHex, 32},
      {"(1436509052.249713) vcan0 123#G0", E::kNotHex, 31},
      {"(1436509052.249713) vcan0 123#x", E::kNotHex, 31},
      {"(1436509052.249713) vcan0 123#112", E::kOddDigitCount, 33},
      {"(1436509052.249713) vcan0 123#1.22", E::kOddDigitCount, 31},
      {"(1436509052.249713) vcan0 123#.11", E::kBadSeparator, 31},
      {"(1436509052.249713) vcan0 123#11.", E::kBadSeparator, 33},
      {"(1436509052.249713) vcan0 123#11..22", E::kBadSeparator, 33},
      {"(1436509052.249713) vcan0 123#112233445566778899", E::kTooManyDataBytes, 47},
      {"(1436509052.249713) vcan0 123#11.22.33.44.55.66.77.88.99", E::kTooManyDataBytes, 55},
      {"(1436509052.249713) vcan0 123#R9", E::kBadRemoteFrame, 32},
      {"(1436509052.249713) vcan0 123#RA", E::kBadRemoteFrame, 32},
      {"(1436509052.249713) vcan0 123#R12", E::kTrailingGarbage, 33},
      {"(1436509052.249713) vcan0 20000040#R", E::kBadRemoteFrame, 36},
      {"(1436509052.249713) vcan0 123#1122_E", E::kBadLen8Dlc, 35},
      {"(1436509052.249713) vcan0 123#1122334455667788_8", E::kBadLen8Dlc, 48},
      {"(1436509052.249713) vcan0 123#1122334455667788_", E::kBadLen8Dlc, 48},
      {"(1436509052.249713) vcan0 123#1122334455667788_EE", E::kTrailingGarbage, 49},
      {"(1436509052.249713) vcan0 123#R4_E", E::kBadLen8Dlc, 33},
      {"(1436509052.249713) vcan0 123##1112233", E::kUnsupportedFormat, 31},
      {"(1436509052.249713) vcan0 123#00 X", E::kTrailingGarbage, 34},
      {"(1436509052.249713) vcan0 123#00 T R", E::kTrailingGarbage, 36},
      {"(1436509052.249713) vcan0 123#00 Tx", E::kTrailingGarbage, 34},
      {"(1436509052.249713) vcan0 123#00\r", E::kNotHex, 33},
      {"(1436509052.249713) vcan0 123#00 # comment", E::kTrailingGarbage, 34},
  };
  for (const BadLine& bad : cases) {
    const CandumpParseResult parsed = parse_candump_line(bad.line);
    EXPECT_EQ(parsed.error, bad.error) << bad.line << ": " << parsed.message;
    EXPECT_EQ(parsed.column, bad.column) << bad.line << ": " << parsed.message;
    EXPECT_FALSE(parsed);
    EXPECT_NE(std::strlen(parsed.message), 0U) << bad.line;
    // Nothing half-parsed leaks out.
    EXPECT_EQ(parsed.timestamp_ns, 0) << bad.line;
    EXPECT_TRUE(parsed.interface.empty()) << bad.line;
    EXPECT_TRUE(same_frame(parsed.frame, can_frame{})) << bad.line;
  }
  // Embedded NUL bytes are characters like any other.
  const std::string with_nul("(1436509052.249713) vcan0 123#0\0", 32);
  EXPECT_EQ(parse_candump_line(with_nul).error, CandumpParseError::kNotHex);
}

TEST(CandumpParse, MessagesSayWhatIsWrong) {
  EXPECT_STREQ(parse_candump_line("(1436509052.249713) vcan0 123#112").message,
               "odd number of hex digits: a data byte needs two");
  EXPECT_STREQ(parse_candump_line("(1436509052.249713) vcan0 123#112233445566778899").message,
               "more than 8 data bytes (CAN FD is not supported)");
  EXPECT_STREQ(parse_candump_line("(1436509052.249713) vcan0 800#").message,
               "standard id above 7FF");
  EXPECT_STREQ(parse_candump_line("(1436509052.249713) vcan0 123##0").message,
               "CAN FD frames (ID##...) are not supported: classic CAN only");
}

TEST(CanFrameToken, ParsesCansendSyntax) {
  const CanFrameTokenResult parsed = parse_can_frame_token("5A1#11.22.33");
  ASSERT_TRUE(parsed) << parsed.message;
  EXPECT_TRUE(same_frame(parsed.frame, make_frame(0x5A1, {0x11, 0x22, 0x33})));
  EXPECT_EQ(parse_can_frame_token("").error, CandumpParseError::kBadId);
  EXPECT_EQ(parse_can_frame_token("").column, 1U);
  EXPECT_EQ(parse_can_frame_token("123").column, 4U);
  EXPECT_EQ(parse_can_frame_token("123#00 ").error,
            CandumpParseError::kNotHex);  // a token has no blanks
  const CanFrameTokenResult bad = parse_can_frame_token("123#0Z");
  EXPECT_EQ(bad.error, CandumpParseError::kNotHex);
  EXPECT_EQ(bad.column, 6U);
  EXPECT_TRUE(same_frame(bad.frame, can_frame{}));
}

// --- reader and writer ---------------------------------------------------------

TEST(CandumpReader, ReadsTheCanUtilsFixture) {
  CandumpReader reader;
  ASSERT_TRUE(reader.open(SWARM_DRIVERS_FIXTURES_DIR "/can_utils_candump.log")) << reader.error();
  std::vector<CandumpReader::Record> records;
  std::vector<std::string> interfaces;
  CandumpReader::Record record;
  CandumpReadStatus status = CandumpReadStatus::kFrame;
  while ((status = reader.next(record)) == CandumpReadStatus::kFrame) {
    records.push_back(record);
    interfaces.emplace_back(record.interface);
  }
  ASSERT_EQ(status, CandumpReadStatus::kEnd) << reader.error();
  ASSERT_EQ(records.size(), 7U);
  EXPECT_EQ(reader.bad_lines(), 0U);
  EXPECT_EQ(reader.frames_read(), 7U);
  EXPECT_TRUE(same_frame(records[0].frame,
                         make_frame(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88})));
  EXPECT_EQ(records[0].timestamp_ns, kTimestamp);
  EXPECT_EQ(interfaces[0], "vcan0");
  EXPECT_TRUE(same_frame(records[1].frame,
                         make_frame(0x1F334455 | CAN_EFF_FLAG, {0xde, 0xad, 0xbe, 0xef})));
  EXPECT_TRUE(same_frame(records[2].frame, make_remote(0x7FF, 0)));
  EXPECT_TRUE(same_frame(records[3].frame, make_remote(0x0A1, 4)));
  EXPECT_TRUE(same_frame(records[4].frame, make_frame(0x100, {})));
  EXPECT_EQ(interfaces[4], "can1");
  EXPECT_EQ(records[5].frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  EXPECT_TRUE(same_frame(records[6].frame, make_frame(0x123 | CAN_EFF_FLAG, {0x01})));
  EXPECT_EQ(records[6].line, 7U);
  EXPECT_EQ(records[6].timestamp_ns, 1436509053'000001'000);
}

TEST(CandumpReader, ReportsBadLinesWithFileAndLineAndGoesOn) {
  const std::string path = temp_path("bad_lines.log");
  write_file(path,
             "# recorded by hand\n"
             "\n"
             "(1436509052.249713) vcan0 123#00\r\n"
             "(1436509052.249714) vcan0 123#0\n"
             "   \n" +
                 std::string(300, 'x') +
                 "\n"
                 "(1436509052.249715) vcan0 124#01\n"
                 "(1436509052.249716) vcan0 125#02");  // no newline at the end
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path)) << reader.error();
  CandumpReader::Record record;
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kFrame) << reader.error();
  EXPECT_EQ(record.line, 3U);
  EXPECT_EQ(record.frame.can_id, 0x123U);
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kBadLine);
  EXPECT_EQ(reader.error(),
            path + ":4: odd number of hex digits: a data byte needs two (column 31)");
  EXPECT_EQ(reader.line_number(), 4U);
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kBadLine);
  EXPECT_EQ(reader.error(), path + ":6: line longer than 256 characters");
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kFrame) << reader.error();
  EXPECT_EQ(record.line, 7U);
  EXPECT_EQ(record.frame.can_id, 0x124U);
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kFrame) << reader.error();
  EXPECT_EQ(record.line, 8U);
  EXPECT_EQ(record.frame.data[0], 0x02);
  EXPECT_EQ(reader.next(record), CandumpReadStatus::kEnd);
  EXPECT_EQ(reader.next(record), CandumpReadStatus::kEnd);
  EXPECT_EQ(reader.bad_lines(), 2U);
  EXPECT_EQ(reader.frames_read(), 3U);
  std::remove(path.c_str());
}

TEST(CandumpReader, SkipsALineLongerThanItsBuffer) {
  const std::string path = temp_path("huge_line.log");
  write_file(path, std::string(200'000, 'y') + "\n(1436509052.249713) vcan0 123#00\n" +
                       std::string(100'000, 'z'));
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  CandumpReader::Record record;
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kBadLine);
  EXPECT_EQ(reader.error(), path + ":1: line longer than 256 characters");
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kFrame) << reader.error();
  EXPECT_EQ(record.line, 2U);
  ASSERT_EQ(reader.next(record), CandumpReadStatus::kBadLine);
  EXPECT_EQ(reader.error(), path + ":3: line longer than 256 characters");
  EXPECT_EQ(reader.next(record), CandumpReadStatus::kEnd);
  std::remove(path.c_str());
}

TEST(CandumpReader, ReportsFilesItCannotRead) {
  CandumpReader reader;
  EXPECT_FALSE(reader.open("/nonexistent/dir/x.log"));
  EXPECT_EQ(reader.error(), "/nonexistent/dir/x.log:0: cannot open: No such file or directory");
  CandumpReader::Record record;
  EXPECT_EQ(reader.next(record), CandumpReadStatus::kFailed);

  CandumpReader directory;
  ASSERT_TRUE(directory.open("/"));  // a directory opens; reading it fails
  EXPECT_EQ(directory.next(record), CandumpReadStatus::kFailed);
  EXPECT_EQ(directory.error(), "/:1: read failed: Is a directory");
}

TEST(CandumpWriter, WritesALogTheReaderReadsBack) {
  const std::string path = temp_path("written.log");
  const std::vector<can_frame> frames = {
      make_frame(0x123, {1, 2, 3}), make_frame(0x12345678 | CAN_EFF_FLAG, {}),
      make_remote(0x321, 2), make_frame(CAN_ERR_FLAG | CAN_ERR_ACK, {0, 0, 0, 0, 0, 0, 0, 0})};
  CandumpWriter writer;
  ASSERT_TRUE(writer.open(path)) << writer.error();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    ReceivedFrame received;
    received.frame = frames[i];
    received.timestamp_ns = kTimestamp + static_cast<std::int64_t>(i) * 1000;
    EXPECT_EQ(writer.write(received, "sim-bus"), CandumpWriteStatus::kWritten);
  }
  can_frame bad = frames[0];
  bad.can_dlc = 12;
  EXPECT_EQ(writer.write(bad, kTimestamp, "sim-bus"), CandumpWriteStatus::kUnformattable);
  EXPECT_EQ(writer.error(), path + ": frame 5 cannot be written: data length (can_dlc) above 8");
  EXPECT_TRUE(writer.flush());
  EXPECT_TRUE(writer.close()) << writer.error();
  EXPECT_EQ(writer.frames_written(), frames.size());

  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "(1436509052.249713) sim-bus 123#010203\n"
            "(1436509052.249714) sim-bus 12345678#\n"
            "(1436509052.249715) sim-bus 321#R2\n"
            "(1436509052.249716) sim-bus 20000020#0000000000000000\n");

  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  CandumpReader::Record record;
  for (const can_frame& frame : frames) {
    ASSERT_EQ(reader.next(record), CandumpReadStatus::kFrame) << reader.error();
    EXPECT_TRUE(same_frame(record.frame, frame));
    EXPECT_EQ(record.interface, "sim-bus");
  }
  EXPECT_EQ(reader.next(record), CandumpReadStatus::kEnd);
  std::remove(path.c_str());
}

TEST(CandumpWriter, ReportsWriteErrors) {
  CandumpWriter writer;
  EXPECT_FALSE(writer.open("/nonexistent/dir/x.log"));
  EXPECT_EQ(writer.error(),
            "/nonexistent/dir/x.log: cannot open for writing: No such file or directory");
  EXPECT_EQ(writer.write(make_frame(0x1, {}), 0, "vcan0"), CandumpWriteStatus::kFailed);

  if (::access("/dev/full", W_OK) != 0)
    GTEST_SKIP() << "no /dev/full to provoke ENOSPC";
  CandumpWriter full;
  ASSERT_TRUE(full.open("/dev/full"));
  EXPECT_EQ(full.write(make_frame(0x1, {}), 0, "vcan0"), CandumpWriteStatus::kWritten);
  EXPECT_FALSE(full.close());  // the buffered line only fails when flushed
  EXPECT_EQ(full.error(), "/dev/full: write failed: No space left on device");
}

TEST(CandumpWriter, Log2ascConvertsEveryFrameItWrites) {
  if (::access("/usr/bin/log2asc", X_OK) != 0) {
    GTEST_SKIP() << "/usr/bin/log2asc not installed (Debian package can-utils): "
                    "cannot cross-check the log format against can-utils";
  }
  const std::string path = temp_path("for_log2asc.log");
  struct Expected {
    can_frame frame;
    const char* asc;  // what log2asc prints after the time and channel
  };
  const std::vector<Expected> expected = {
      {make_frame(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88}),
       "123 Rx d 8 11 22 33 44 55 66 77 88"},
      {make_frame(0x1F334455 | CAN_EFF_FLAG, {0xde, 0xad}), "1F334455x Rx d 2 DE AD"},
      {make_remote(0x7FF, 0), "7FF Rx r 0"},
      {make_remote(0x12345678 | CAN_EFF_FLAG, 5), "12345678x Rx r 5"},
      {make_frame(0x001, {}), "1 Rx d 0"},
      {make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}), "ErrorFrame"},
  };
  CandumpWriter writer;
  ASSERT_TRUE(writer.open(path)) << writer.error();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(writer.write(expected[i].frame,
                           kTimestamp + static_cast<std::int64_t>(i) * 10'000'000, "vcan0"),
              CandumpWriteStatus::kWritten);
  }
  ASSERT_TRUE(writer.close()) << writer.error();

  const std::string command = "/usr/bin/log2asc -I '" + path + "' vcan0";
  std::FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::vector<std::string> converted;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) {
    // Frame lines start with the relative time ("   0.010000 1  123 ...").
    std::istringstream fields(buffer);
    std::string time;
    std::string channel;
    fields >> time >> channel;
    if (time.find('.') == std::string::npos || channel != "1")
      continue;  // the banner
    std::string rest;
    std::string word;
    while (fields >> word)
      rest += (rest.empty() ? "" : " ") + word;
    converted.push_back(rest);
  }
  EXPECT_EQ(::pclose(pipe), 0);
  ASSERT_EQ(converted.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_EQ(converted[i], expected[i].asc);
  std::remove(path.c_str());
}

// --- replay --------------------------------------------------------------------

std::int64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// A CanPort that records what is written and when, and answers writes from a
// script (kSent once the script is used up).
class RecordingPort final : public CanPort {
 public:
  struct Write {
    can_frame frame;
    std::int64_t monotonic_ns;
    WriteStatus status;
  };

  ReadStatus read(ReceivedFrame&) noexcept override { return ReadStatus::kEmpty; }
  WriteStatus write(const can_frame& frame) noexcept override {
    const WriteStatus status = next_ < script_.size() ? script_[next_++] : WriteStatus::kSent;
    writes_.push_back({frame, monotonic_ns(), status});
    if (status == WriteStatus::kSent)
      ++counters_.frames_sent;
    if (status == WriteStatus::kBusy)
      ++counters_.tx_busy;
    return status;
  }
  [[nodiscard]] int poll_fd() const noexcept override { return -1; }
  [[nodiscard]] const CanPortCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] BusState bus_state() const noexcept override { return BusState::kErrorActive; }
  [[nodiscard]] int last_errno() const noexcept override { return EIO; }
  [[nodiscard]] std::string_view interface_name() const noexcept override { return "fake"; }

  void script(std::vector<WriteStatus> statuses) { script_ = std::move(statuses); }
  [[nodiscard]] std::vector<Write> sent() const {
    std::vector<Write> result;
    for (const Write& w : writes_) {
      if (w.status == WriteStatus::kSent)
        result.push_back(w);
    }
    return result;
  }
  [[nodiscard]] const std::vector<Write>& writes() const { return writes_; }

 private:
  std::vector<WriteStatus> script_;
  std::size_t next_ = 0;
  std::vector<Write> writes_;
  CanPortCounters counters_;
};

// A log whose frame k (id 0x100 + k) is at offsets_ms[k] after the first.
std::string timed_log(const std::vector<std::int64_t>& offsets_ms) {
  std::string path = temp_path("timed_" + std::to_string(offsets_ms.size()) + ".log");
  CandumpWriter writer;
  EXPECT_TRUE(writer.open(path));
  for (std::size_t k = 0; k < offsets_ms.size(); ++k) {
    writer.write(make_frame(static_cast<canid_t>(0x100 + k), {static_cast<std::uint8_t>(k)}),
                 kTimestamp + offsets_ms[k] * 1'000'000, "vcan0");
  }
  EXPECT_TRUE(writer.close());
  return path;
}

TEST(CandumpReplay, OriginalTimingWritesEachFrameAtItsTime) {
  const std::vector<std::int64_t> offsets_ms = {0, 20, 50, 100, 180, 250};
  const std::string path = timed_log(offsets_ms);
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  const std::int64_t before = monotonic_ns();
  const ReplayResult result = replay_candump(reader, port, {});
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.frames_written, offsets_ms.size());
  const auto sent = port.sent();
  ASSERT_EQ(sent.size(), offsets_ms.size());
  for (std::size_t k = 0; k < sent.size(); ++k) {
    EXPECT_EQ(sent[k].frame.can_id, 0x100 + k);
    // Never early: frame k's deadline is at least `before` + its offset.
    EXPECT_GE(sent[k].monotonic_ns - before, offsets_ms[k] * 1'000'000) << "frame " << k;
  }
  // A loose sanity bound only (timing is measured in benchmarks, not
  // asserted here): the replay does not take seconds longer than the log.
  EXPECT_LE(sent.back().monotonic_ns - before, (offsets_ms.back() + 1000) * 1'000'000);
  std::remove(path.c_str());
}

TEST(CandumpReplay, FastModeIgnoresTheTimestamps) {
  const std::vector<std::int64_t> offsets_ms = {0, 100, 200, 300};
  const std::string path = timed_log(offsets_ms);
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  ReplayOptions options;
  options.timing = ReplayTiming::kAsFastAsPossible;
  const std::int64_t before = monotonic_ns();
  const ReplayResult result = replay_candump(reader, port, options);
  const std::int64_t took = monotonic_ns() - before;
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.frames_written, 4U);
  EXPECT_LT(took, 300'000'000) << "fast replay took " << took << " ns for a 300 ms log";
  std::remove(path.c_str());
}

TEST(CandumpReplay, TimeGoingBackwardsRestartsTheClock) {
  // Two captures in one file: the second starts earlier than the first ended.
  const std::vector<std::int64_t> offsets_ms = {0, 60, -1000, -960};
  const std::string path = timed_log(offsets_ms);
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  const std::int64_t before = monotonic_ns();
  ASSERT_TRUE(replay_candump(reader, port, {}));
  const auto sent = port.sent();
  ASSERT_EQ(sent.size(), 4U);
  // Never early: the second capture starts when the first ended (60 ms)
  // and its second frame is 40 ms into it; the 1 s jump back is not slept.
  EXPECT_GE(sent[1].monotonic_ns - before, 60'000'000);
  EXPECT_GE(sent[3].monotonic_ns - before, 100'000'000);
  EXPECT_LE(sent[3].monotonic_ns - before, 100'000'000 + 900'000'000);
  std::remove(path.c_str());
}

TEST(CandumpReplay, RetriesABusyPortThenCountsTheFrameAsDropped) {
  const std::string path = timed_log({0, 0, 0});
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  // Frame 0: busy twice, then sent. Frame 1: busy on every try. Frame 2: sent.
  std::vector<WriteStatus> script = {WriteStatus::kBusy, WriteStatus::kBusy, WriteStatus::kSent};
  script.insert(script.end(), kReplayBusyRetryLimit + 1, WriteStatus::kBusy);
  port.script(script);
  ReplayOptions options;
  options.timing = ReplayTiming::kAsFastAsPossible;
  const ReplayResult result = replay_candump(reader, port, options);
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.frames_written, 2U);
  EXPECT_EQ(result.frames_dropped_busy, 1U);
  EXPECT_EQ(result.busy_retries, 2U + kReplayBusyRetryLimit);
  const auto sent = port.sent();
  ASSERT_EQ(sent.size(), 2U);
  EXPECT_EQ(sent[0].frame.can_id, 0x100U);
  EXPECT_EQ(sent[1].frame.can_id, 0x102U);
  EXPECT_EQ(port.writes().size(), 3U + kReplayBusyRetryLimit + 1U + 1U);
  std::remove(path.c_str());
}

TEST(CandumpReplay, CountsRefusedAndBusOffFramesAndStopsOnAFailedPort) {
  const std::string path = timed_log({0, 0, 0, 0});
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  port.script({WriteStatus::kInvalid, WriteStatus::kBusOff, WriteStatus::kFailed});
  ReplayOptions options;
  options.timing = ReplayTiming::kAsFastAsPossible;
  const ReplayResult result = replay_candump(reader, port, options);
  EXPECT_FALSE(result);
  EXPECT_EQ(result.error, path + ":3: write failed: " + std::strerror(EIO));
  EXPECT_EQ(result.frames_refused, 1U);
  EXPECT_EQ(result.frames_dropped_bus_off, 1U);
  EXPECT_EQ(result.frames_written, 0U);
  EXPECT_EQ(port.writes().size(), 3U);  // nothing after the failure
  std::remove(path.c_str());
}

TEST(CandumpReplay, FiltersByInterface) {
  const std::string path = temp_path("two_interfaces.log");
  write_file(path,
             "(1436509052.000000) can0 100#00\n"
             "(1436509052.000001) can1 101#01\n"
             "(1436509052.000002) can0 102#02\n");
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  ReplayOptions options;
  options.timing = ReplayTiming::kAsFastAsPossible;
  options.interface_filter = "can1";
  const ReplayResult result = replay_candump(reader, port, options);
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.frames_written, 1U);
  EXPECT_EQ(result.frames_filtered, 2U);
  ASSERT_EQ(port.sent().size(), 1U);
  EXPECT_EQ(port.sent()[0].frame.can_id, 0x101U);
  std::remove(path.c_str());
}

TEST(CandumpReplay, BadLinesStopOrAreSkippedAndCounted) {
  const std::string path = temp_path("replay_bad.log");
  write_file(path,
             "(1436509052.000000) can0 100#00\n"
             "(1436509052.000001) can0 1X1#01\n"
             "(1436509052.000002) can0 102#02\n");
  {
    CandumpReader reader;
    ASSERT_TRUE(reader.open(path));
    RecordingPort port;
    ReplayOptions options;
    options.timing = ReplayTiming::kAsFastAsPossible;
    const ReplayResult result = replay_candump(reader, port, options);
    EXPECT_FALSE(result);
    EXPECT_EQ(result.error, path + ":2: id is not hex (column 27)");
    EXPECT_EQ(result.bad_lines, 1U);
    EXPECT_EQ(port.sent().size(), 1U);
  }
  {
    CandumpReader reader;
    ASSERT_TRUE(reader.open(path));
    RecordingPort port;
    ReplayOptions options;
    options.timing = ReplayTiming::kAsFastAsPossible;
    options.bad_lines = BadLinePolicy::kSkipAndCount;
    std::vector<std::string> told;
    options.on_bad_line = [&told](std::string_view message) { told.emplace_back(message); };
    const ReplayResult result = replay_candump(reader, port, options);
    ASSERT_TRUE(result) << result.error;
    EXPECT_EQ(result.bad_lines, 1U);
    EXPECT_EQ(result.frames_written, 2U);
    ASSERT_EQ(told.size(), 1U);
    EXPECT_EQ(told[0], path + ":2: id is not hex (column 27)");
  }
  std::remove(path.c_str());
}

TEST(CandumpReplay, StopsWhenAsked) {
  const std::string path = timed_log({0, 10, 20});
  CandumpReader reader;
  ASSERT_TRUE(reader.open(path));
  RecordingPort port;
  volatile std::sig_atomic_t stop = 1;
  ReplayOptions options;
  options.stop_requested = &stop;
  const ReplayResult result = replay_candump(reader, port, options);
  EXPECT_TRUE(result);
  EXPECT_TRUE(result.stopped);
  EXPECT_TRUE(port.writes().empty());
  std::remove(path.c_str());
}

// --- allocation ----------------------------------------------------------------

TEST(CandumpAllocation, FormatAndParseNeverTouchTheHeap) {
  const std::array<can_frame, 4> frames = {
      make_frame(0x123, {1, 2, 3, 4, 5, 6, 7, 8}), make_frame(0x1ABCDEF | CAN_EFF_FLAG, {9}),
      make_remote(0x7FF, 3), make_frame(CAN_ERR_FLAG | CAN_ERR_PROT, {0, 0, 1, 2, 0, 0, 0, 0})};
  const std::array<std::string_view, 3> bad_lines = {"(1436509052.249713) vcan0 123#112",
                                                     "(1436509052.2497) vcan0 123#00", "garbage"};
  std::array<char, kCandumpLineCapacity> line{};
  std::size_t parsed_ok = 0;
  std::size_t rejected = 0;
  const long before = swarm::testing::heap_operations();
  for (int round = 0; round < 100; ++round) {
    for (const can_frame& frame : frames) {
      const std::size_t length = format_candump_line(frame, kTimestamp + round, "can0", line);
      if (parse_candump_line({line.data(), length}))
        ++parsed_ok;
      if (parse_can_frame_token("123#11.22"))
        ++parsed_ok;
    }
    for (const std::string_view bad : bad_lines) {
      if (!parse_candump_line(bad))
        ++rejected;
    }
  }
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after - before, 0);
  EXPECT_EQ(parsed_ok, 800U);
  EXPECT_EQ(rejected, 300U);
}

}  // namespace
}  // namespace swarm::drivers
