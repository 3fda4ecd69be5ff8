#include "swarm/firmware_app/command_line.hpp"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace swarm::firmware_app {
namespace {

CommandLineResult parse(std::vector<std::string_view> arguments) {
  return parse_command_line(arguments);
}

TEST(CommandLine, ReadsTheConfigPathInBothSpellings) {
  auto result = parse({"--config", "robot.yaml"});
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.command_line.config_path, "robot.yaml");
  EXPECT_EQ(result.command_line.request, CommandLine::Request::kRun);
  result = parse({"--config=/etc/robot.yaml"});
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.command_line.config_path, "/etc/robot.yaml");
}

TEST(CommandLine, HelpAndVersionNeedNoConfig) {
  EXPECT_EQ(parse({"--help"}).command_line.request, CommandLine::Request::kHelp);
  EXPECT_EQ(parse({"--version"}).command_line.request, CommandLine::Request::kVersion);
  EXPECT_NE(version_text().find("firmware_app"), std::string::npos);
}

TEST(CommandLine, NamesWhatIsWrong) {
  EXPECT_EQ(parse({}).error, "missing --config FILE");
  EXPECT_EQ(parse({"--config"}).error, "--config needs a file name");
  EXPECT_EQ(parse({"--config="}).error, "--config needs a file name");
  EXPECT_EQ(parse({"--config", "a.yaml", "--rate", "100"}).error, "unknown argument '--rate'");
}

TEST(CommandLine, ReadsCheckStatsAndDuration) {
  const auto parsed =
      parse({"--config", "a.yaml", "--check", "--stats=s.json", "--duration", "2.5"});
  ASSERT_TRUE(parsed) << parsed.error;
  EXPECT_TRUE(parsed.command_line.check_only);
  EXPECT_EQ(parsed.command_line.stats_path, "s.json");
  EXPECT_DOUBLE_EQ(parsed.command_line.duration_s, 2.5);
  EXPECT_EQ(parse({"--config", "a.yaml", "--stats"}).error, "--stats needs a value");
  EXPECT_EQ(parse({"--config", "a.yaml", "--duration", "0"}).error,
            "--duration: '0' is not a number of seconds > 0");
  EXPECT_EQ(parse({"--config", "a.yaml", "--duration=1s"}).error,
            "--duration: '1s' is not a number of seconds > 0");
}

TEST(CommandLine, ReadsTheLifelineDescriptor) {
  EXPECT_EQ(parse({"--config", "a.yaml"}).command_line.lifeline_fd, -1) << "none by default";
  const auto parsed = parse({"--config", "a.yaml", "--lifeline", "3"});
  ASSERT_TRUE(parsed) << parsed.error;
  EXPECT_EQ(parsed.command_line.lifeline_fd, 3);
  EXPECT_EQ(parse({"--config", "a.yaml", "--lifeline=12"}).command_line.lifeline_fd, 12);
  for (const char* bad : {"2", "-1", "x", "3x", "99999999999"}) {
    EXPECT_EQ(parse({"--config", "a.yaml", "--lifeline", bad}).error,
              std::string("--lifeline: '") + bad + "' is not a file descriptor number >= 3")
        << bad;
  }
  EXPECT_EQ(parse({"--config", "a.yaml", "--lifeline"}).error, "--lifeline needs a value");
}

}  // namespace
}  // namespace swarm::firmware_app
