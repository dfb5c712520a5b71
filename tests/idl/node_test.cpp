// The node chassis (jointnet::node) and the base (jointnet/error.hpp, text.hpp, paths.hpp): the
// shared options round-trip through to_args(), bad values are usage errors naming the flag, the
// logger's rate limit holds back and counts, StatusBoard refuses statuses of another joint.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "jointnet/dds/status_board.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/log.hpp"
#include "jointnet/node/options.hpp"
#include "jointnet/paths.hpp"
#include "jointnet/text.hpp"

namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
namespace jn = jointnet;

/// Parses `args` with the shared flags; returns the exit code parse_command_line gives (or -1).
int parse(jn::node::NodeOptions& o, std::vector<std::string> args) {
  CLI::App app{"test"};
  jn::node::add_node_options(app, o);
  args.insert(args.begin(), "prog");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  const auto rc = jn::node::parse_command_line(app, static_cast<int>(argv.size()), argv.data());
  return rc ? *rc : -1;
}

TEST(NodeOptions, EverySharedFlagRoundTripsThroughToArgs) {
  jn::node::NodeOptions a;
  ASSERT_EQ(
      parse(a, {"--domain", "17", "--qos-file", "/q.xml", "--profile", "udp_only", "--qos-variant",
                "best_effort", "--impair", "delay=2ms,loss=1%", "--rt-priority", "40", "--cpus",
                "0-1", "--mlockall", "--dds-event-thread", "low", "--quiet"}),
      -1);
  EXPECT_EQ(a.domain, 17);
  EXPECT_EQ(a.impairment.delay_ns, 2'000'000);
  EXPECT_DOUBLE_EQ(a.impairment.loss, 0.01);
  EXPECT_EQ(a.log_level(), jn::node::LogLevel::kWarn);
  jn::node::NodeOptions b;
  ASSERT_EQ(parse(b, a.to_args()), -1);
  EXPECT_EQ(b.to_args(), a.to_args());
  EXPECT_EQ(b.realtime.rt_priority, 40);
  EXPECT_EQ(b.realtime.cpus, "0-1");
  EXPECT_TRUE(b.realtime.mlockall);
  EXPECT_TRUE(b.dds_event_low);
  const auto p = b.participant("jointnet-test");
  EXPECT_TRUE(p.lower_event_thread);
  EXPECT_FALSE(jn::node::NodeOptions{}.participant("jointnet-test").lower_event_thread);
  EXPECT_EQ(p.domain, 17);
  EXPECT_EQ(p.profile, "udp_only");
  EXPECT_EQ(p.qos_variant, "best_effort");
  EXPECT_TRUE(p.impairment.active());
  // Nothing set: nothing passed on.
  EXPECT_TRUE(jn::node::NodeOptions{}.to_args().empty());
}

TEST(NodeOptions, BadValuesAreUsageErrors) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--domain", "500"},
                                              {"--impair", "loss=150%"},
                                              {"--cpus", "3-1"},
                                              {"--qos-variant", "fastest"},
                                              {"--rt-priority", "100"},
                                              {"--dds-event-thread", "lowest"}}) {
    jn::node::NodeOptions o;
    testing::internal::CaptureStderr();
    EXPECT_EQ(parse(o, bad), jn::to_int(jn::ExitCode::kUsage)) << bad[0];
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_THAT(err, HasSubstr(bad[0])) << err;
  }
}

// 232 is the RTPS maximum, but with the project's 64 initial peers Fast DDS 2.9 exits on it: a
// usage error that says why, not a silent exit 1 from inside Fast DDS.
TEST(NodeOptions, DomainTwoHundredThirtyTwoIsRefusedSayingWhy) {
  jn::node::NodeOptions ok;
  EXPECT_EQ(parse(ok, {"--domain", "231"}), -1);
  EXPECT_EQ(ok.domain, 231);
  for (const auto& [bad, why] :
       {std::pair{"232",
                  "is out of range (expected a DDS domain id 0..231): on 232 the 64 initial "
                  "peers every jointnet participant probes get port numbers above 65535"},
        std::pair{"-1", "is out of range (expected a DDS domain id 0..231)"},
        std::pair{"7x", "'7x' is not an integer"}}) {
    jn::node::NodeOptions o;
    testing::internal::CaptureStderr();
    EXPECT_EQ(parse(o, {"--domain", bad}), jn::to_int(jn::ExitCode::kUsage)) << bad;
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_THAT(err, HasSubstr(why)) << err;
  }
}

TEST(RunMain, MapsErrorsToTheirExitCodes) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(jn::node::run_main("t", [] { return 0; }), 0);
  EXPECT_EQ(jn::node::run_main("t", []() -> int { throw jn::ConfigError("bad file x"); }), 1);
  EXPECT_EQ(jn::node::run_main("t", []() -> int { throw jn::SolverError("cvode", -1); }),
            jn::to_int(jn::ExitCode::kSolverFailed));
  EXPECT_EQ(jn::node::run_main("t", []() -> int { throw jn::TimeoutError("nobody"); }),
            jn::to_int(jn::ExitCode::kNotDiscovered));
  EXPECT_EQ(jn::node::run_main("t", []() -> int { throw std::runtime_error("x"); }), 1);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_THAT(err, HasSubstr("t: error: bad file x"));
}

TEST(Logger, RateLimitedLinesAreHeldBackAndCounted) {
  jn::node::Logger log("jointnet-test");
  jn::node::RateLimit slot;
  slot.interval_ns = 1'000'000'000;
  testing::internal::CaptureStderr();
  log.warn_every(slot, 1'000, "tick %d late", 1);                                   // printed
  for (int k = 2; k <= 5; ++k) log.warn_every(slot, 1'000 + k, "tick %d late", k);  // held
  log.warn_every(slot, 2'000'001'000, "tick %d late", 6);  // printed, 4 held back
  log.info("plain %s", "line");
  log.set_level(jn::node::LogLevel::kWarn);
  log.info("dropped at warn level");
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err,
            "[jointnet-test] warning: tick 1 late\n"
            "[jointnet-test] warning: tick 6 late (4 similar lines held back)\n"
            "[jointnet-test] plain line\n");
}

TEST(Logger, LongLinesAreCutNotOverflowed) {
  jn::node::Logger log("t");
  const std::string big(5000, 'x');
  testing::internal::CaptureStderr();
  log.error("%s", big.c_str());
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err.size(), static_cast<std::size_t>(jn::node::Logger::kMaxLine));
  EXPECT_EQ(err.back(), '\n');
}

TEST(Text, NumbersAndParsing) {
  EXPECT_EQ(jn::format_number(0.25), "0.25");
  EXPECT_EQ(jn::format_number(1e-7), "1e-07");
  EXPECT_EQ(jn::format_number(2.0 / 3.0, 3), "0.667");
  const double x = 0.1 + 0.2;
  EXPECT_EQ(std::stod(jn::exact_number(x)), x);
  EXPECT_THAT(jn::split("a,b,", ','), ElementsAre("a", "b", ""));
  EXPECT_EQ(jn::trim("  7 \t"), "7");
  EXPECT_DOUBLE_EQ(jn::parse_number(" 2.5 ", "--x"), 2.5);
  try {
    jn::parse_number("2.5x", "--set Q5");
    FAIL();
  } catch (const jn::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--set Q5: '2.5x' is not a number"));
  }
  EXPECT_THROW(jn::parse_number("inf", "--x"), jn::ConfigError);
}

TEST(Paths, TheBuildTreeMirrorsTheInstalledLayout) {
  // This test runs from build/tests/, one folder below the build folder, like every executable.
  EXPECT_TRUE(std::filesystem::is_regular_file(jn::default_qos_file())) << jn::default_qos_file();
  EXPECT_TRUE(std::filesystem::is_regular_file(jn::default_robot_file()));
  EXPECT_TRUE(std::filesystem::is_regular_file(jn::plot_script("plot_run.py")));
}

TEST(StatusBoard, KeepsTheLatestPerJointAndRefusesOtherJoints) {
  jn::dds::StatusBoard board(3);
  jn::dds::StatusSample s;
  s.joint_id = 2;
  s.active_version = 4;
  EXPECT_TRUE(board.update(s, 2));
  EXPECT_FALSE(board.update(s, 3));  // joint 2's status on joint 3's topic
  s.joint_id = 9;
  EXPECT_FALSE(board.update(s));  // no such joint
  EXPECT_TRUE(board.has(2));
  EXPECT_FALSE(board.has(3));
  EXPECT_EQ(board.at(2).active_version, 4u);
  const auto pred = [](const jn::dds::StatusSample& st) { return st.active_version == 4; };
  EXPECT_THAT(board.missing(pred), ElementsAre(1, 3));
  EXPECT_FALSE(board.all(pred));
  for (std::uint16_t j : {1, 3}) {
    s.joint_id = j;
    s.active_version = 4;
    board.update(s, j);
  }
  EXPECT_TRUE(board.all(pred));
  EXPECT_EQ(jn::dds::StatusBoard::list({1, 3, 4}), "1, 3, 4");
  board.reset(2);
  EXPECT_FALSE(board.has(1));
}

}  // namespace
