// `jointnet run` under faults (issue 12), end to end through the launcher (DDS domains 23-24):
// kill -9 of agent 2 mid-run and its restart (--kill-agent / --restart-agent): the run goes on
// (--on-fault continue, the realtime default), records the fault, reports joint 2's figures as
// faulted, judges the other joints, and joint 2 resumes bumplessly; bad fault options are refused
// naming the option and the value. (The cold start at home is safety_integration_test's: the
// built-in experiments hold r = 0 on the motor position, not the home equilibrium's.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_support.hpp"
#include "domain_cleanup.hpp"

namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;

const std::string kJointnet = std::string(JOINTNET_BINARY_DIR) + "/deploy/jointnet";

cli_test::CommandResult run(const std::string& args) {
  return cli_test::run_command(kJointnet + " " + args);
}

TEST(SafetyRun, KilledAndRestartedAgentResumesBumplesslyAndTheOtherJointsPassTheirChecks) {
  const cli_test::DomainCleanup cleanup{23};  // what the killed agent left
  const auto out = cli_test::fresh_dir("jointnet_safety_run", "kill");
  // The step experiment: every joint holds home for 2 s (the cold start), then steps; agent 2 is
  // killed 3 s after the plant started and a fresh one started 0.3 s later (10 s: the others
  // settle again after the disturbance).
  const auto r =
      run("run --mode realtime --experiment step --duration 10 --domain 23 --no-plots "
          "--kill-agent 2@3.0 --restart-agent 2@3.3 --out " +
          out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::Not(::testing::HasSubstr("step window")));  // 8 s: long enough
  const auto s = cli_test::read_json(out / "summary.json");
  ASSERT_EQ(s["faults"].size(), 1u) << s.dump(1);
  const auto& f = s["faults"][0];
  EXPECT_EQ(f["joint"], 2);
  EXPECT_EQ(f["status"], 137);  // 128 + SIGKILL
  EXPECT_TRUE(f["injected"].get<bool>());
  EXPECT_FALSE(f["restarted_at_s"].is_null());
  ASSERT_FALSE(f["safe_tick"].is_null()) << f.dump();
  ASSERT_TRUE(f.contains("resume")) << f.dump();
  const double ratio = f["resume"]["ratio"].get<double>();
  std::printf(
      "[ kill -9 + restart of agent 2 ] drive safe at tick %lld, resumed at tick %lld: jump %.4g "
      "V, "
      "typical per-tick change %.4g V, ratio %.2f\n",
      f["safe_tick"].get<long long>(), f["resume"]["tick"].get<long long>(),
      f["resume"]["jump_v"].get<double>(), f["resume"]["typical_change_v"].get<double>(), ratio);
  EXPECT_LE(ratio, 3.0);
  EXPECT_TRUE(s["checks"]["bumpless_resume"].get<bool>());
  EXPECT_TRUE(s["checks"]["passed"].get<bool>()) << s["checks"].dump();
  // Joint 2's figures are reported as faulted, the others are judged (and not faulted).
  for (const auto& j : s["joints"]) {
    ASSERT_TRUE(j.contains("step")) << j.dump();
    EXPECT_EQ(j["step"].value("faulted", false), j["joint"] == 2) << j.dump();
  }
  EXPECT_EQ(s["phases"][0]["faulted_joints"], nlohmann::json::array({2}));
  EXPECT_THAT(r.output, HasSubstr("fault in phase step: agent 2 exited (status 137"));
  EXPECT_THAT(r.output, HasSubstr("restarted, resumed at tick"));
  // The restarted agent wrote its own log; the plant's drive summary saw the watchdog trip.
  EXPECT_TRUE(fs::exists(out / "logs" / "1_step.agent2.restart.log"));
  const auto plant = cli_test::read_json(out / "phases" / "1_step.plant.json");
  EXPECT_GE(plant["drives"]["per_joint"][1]["watchdog_trips"].get<int>(), 1) << plant.dump();
  EXPECT_EQ(cli_test::count_nodes(23), 0);
  fs::remove_all(out);
}

TEST(SafetyRun, BadFaultOptionsAreRefusedNamingTheOptionAndTheValue) {
  const cli_test::DomainCleanup cleanup{24};
  const auto out = cli_test::fresh_dir("jointnet_safety_run", "bad");
  const std::string tail = " --domain 24 --no-plots --out " + (out / "o").string();
  const struct {
    std::string args, expected;
  } cases[] = {
      {"--on-fault sometimes", "--on-fault 'sometimes': expected continue or stop"},
      {"--kill-agent 2", "--kill-agent '2': expected JOINT@SECONDS"},
      {"--kill-agent 0@1", "--kill-agent '0@1'"},
      {"--kill-agent 2@-1", "--kill-agent '2@-1'"},
      {"--restart-agent 2@soon", "--restart-agent '2@soon'"},
      {"--kill-agent 9@1", "--kill-agent 9@1: joint 9 is not a joint of this robot (1..4)"},
      {"--mode lockstep --on-fault continue", "--on-fault continue needs --mode realtime"},
      {"--mode lockstep --kill-agent 2@1", "--kill-agent needs --mode realtime"},
      {"--on-fault stop --restart-agent 2@1", "--restart-agent needs --on-fault continue"},
      {"--watchdog-ms 0", "--watchdog-ms = 0 is out of range (1..3600000 ms)"},
      {"--watchdog-ms -5", "--watchdog-ms = -5 is out of range"},
      {"--safe-law brake", "--safe-law 'brake': expected zero or damping:KDM"},
      {"--safe-law damping:-1", "--safe-law 'damping:-1'"},
      {"--safe-law damping:", "--safe-law 'damping:'"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run("run " + c.args + tail);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.expected));
  }
  EXPECT_EQ(cli_test::count_nodes(24), 0);
  fs::remove_all(out);
}

// --watchdog-ms and --safe-law reach the plant (domain 34): its summary of the phase says the
// drive watchdog and the safe law it ran with. Lockstep: the pass-through is what is tested, and
// a lockstep run's checks do not depend on the machine's load.
TEST(SafetyRun, WatchdogAndSafeLawOptionsReachThePlant) {
  const cli_test::DomainCleanup cleanup{34};
  const auto out = cli_test::fresh_dir("jointnet_safety_run", "watchdog");
  const auto r =
      run("run --mode lockstep --experiment step --duration 3 --domain 34 --no-plots "
          "--watchdog-ms 45 --safe-law damping:0.25 --out " +
          out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto plant = cli_test::read_json(out / "phases" / "1_step.plant.json");
  EXPECT_EQ(plant["drives"]["watchdog_ms"], 45) << plant["drives"].dump();
  EXPECT_EQ(plant["drives"]["safe_law"], "damping:0.25") << plant["drives"].dump();
  EXPECT_EQ(cli_test::count_nodes(34), 0);
  // A 1 s step window for compact_arm's joint 2 (1.48 s settling by design): the run says so,
  // naming the option, its value and the duration that would do (a lockstep run still passes:
  // deterministic, but judged on a joint that is still settling).
  EXPECT_THAT(r.output, ::testing::HasSubstr("warning: --duration 3: the step window of phase "
                                             "step is 1 s, but joint 2 settles (2 %) in 1.48 s"));
  EXPECT_THAT(r.output, ::testing::HasSubstr("give --duration 4.5 or more"));
  fs::remove_all(out);
}

}  // namespace
