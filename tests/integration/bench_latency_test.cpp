// `jointnet bench latency` end to end: the real launcher runs the plant, 4 agents and the designer
// in realtime mode over real DDS (own domains 212-214), with the same-run ping-pong floor. Checks
// the outputs, that the plant, summary.json and latency.json agree on the loop latency, that every
// timestamp is monotonic, that a deliberately slowed agent (the agent's
// --test-delay-us hook) shows up as that hop's latency and as missed ticks, and bad options.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.hpp"
#include "jointnet/dds/shm_cleanup.hpp"

namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;

const std::string kJointnet = std::string(JOINTNET_BINARY_DIR) + "/deploy/jointnet";

using cli_test::read_json;

cli_test::CommandResult run(const std::string& args) {
  return cli_test::run_command(kJointnet + " " + args);
}

fs::path fresh_dir(const std::string& name) {
  return cli_test::fresh_dir("jointnet_bench_latency", name);
}

class BenchLatency : public ::testing::Test {
 protected:
  void TearDown() override { jointnet::dds::clean_shm(); }
};

TEST_F(BenchLatency, ReportsEveryHopTheFloorAndMonotonicTimestamps) {
  const auto out = fresh_dir("udp");
  const auto r =
      run("bench latency --duration 3 --domain 212 --pingpong-count 2000 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ping-pong RTT (floor)"));
  EXPECT_THAT(r.output, HasSubstr("loop p50 / ping-pong p50"));
  const auto j = read_json(out / "latency.json");
  const auto& a = j["analysis"];
  EXPECT_EQ(j["transport"], "udp");  // the default: the nodes' default transport
  EXPECT_EQ(j["profile"], "udp_only");
  EXPECT_EQ(a["joints"], 4);
  EXPECT_EQ(a["ticks"], 3000);
  // Timestamps: every stamp of every joint-tick in order, ticks advancing by T.
  EXPECT_EQ(a["monotonic_violations"], 0) << a["first_violations"].dump();
  // Every hop measured for (nearly) every joint-tick; the loop is the sum of the hops, so its
  // p50 lies between the largest hop's p50 and the sum of the hops' p99.9.
  const auto& h = a["all_joints"];
  EXPECT_GT(h["loop_us"]["count"].get<int>(), 4 * 3000 * 9 / 10);
  double sum_p999 = 0.0, max_p50 = 0.0;
  for (const char* hop : {"plant_to_agent_us", "agent_compute_us", "agent_to_plant_us"}) {
    EXPECT_GT(h[hop]["p50"].get<double>(), 0.0) << hop;
    sum_p999 += h[hop]["p999"].get<double>();
    max_p50 = std::max(max_p50, h[hop]["p50"].get<double>());
  }
  EXPECT_GT(h["loop_us"]["p50"].get<double>(), max_p50);
  EXPECT_LT(h["loop_us"]["p50"].get<double>(), sum_p999);
  // The floor was measured in the same run with the same profile and the loop is above it.
  EXPECT_EQ(j["pingpong"]["profile"], "udp_only");
  EXPECT_EQ(j["pingpong"]["round_trips"], 2000);
  EXPECT_GT(j["pingpong"]["rtt_us"]["p50"].get<double>(), 0.0);
  // ... and again after the loop: the floor is the mean of the two (issue 14, target 3).
  EXPECT_EQ(j["pingpong_after"]["profile"], "udp_only");
  EXPECT_EQ(j["pingpong_after"]["round_trips"], 2000);
  const double before = j["pingpong"]["rtt_us"]["p50"].get<double>();
  const double after = j["pingpong_after"]["rtt_us"]["p50"].get<double>();
  EXPECT_DOUBLE_EQ(j["floor_p50_us"].get<double>(), 0.5 * (before + after));
  EXPECT_GT(j["loop_over_floor_p50"].get<double>(), 0.0);
  EXPECT_THAT(r.output, HasSubstr("ping-pong RTT (after)"));
  // Losses: the agents' own counts are there. On loopback with reliable QoS nothing is lost on a
  // quiet machine, but a stall can cost states even so (KEEP_LAST 4 history: a reliable writer
  // replaces unacknowledged samples). Whatever the machine does, the counts are consistent: a
  // state the agent never got has no command at the plant, and a missing command is a deadline
  // miss.
  for (const auto& pj : a["per_joint"]) {
    SCOPED_TRACE(pj.dump());
    EXPECT_EQ(pj["states_published"], 3000);
    ASSERT_FALSE(pj["states_lost"].is_null());
    EXPECT_GE(pj["states_lost"].get<int>(), 0);
    EXPECT_LE(pj["states_lost"].get<int>(), pj["commands_missing"].get<int>());
    EXPECT_LE(pj["commands_missing"].get<int>(), pj["deadline_misses"].get<int>());
  }
  // The tick timing: 1 kHz on average.
  EXPECT_NEAR(a["tick"]["period_mean_us"].get<double>(), 1000.0, 1.0);
  for (const char* png : {"latency_hist.png", "latency_time.png", "tick_jitter.png"})
    EXPECT_TRUE(fs::exists(out / png)) << png;
  fs::remove_all(out);
}

TEST_F(BenchLatency, ASlowedAgentShowsUpAsItsHopLatencyAndAsMissedTicks) {
  // Agent 2 busy-waits 900 us after each state: its compute hop alone is ~0.9 T, so with the two
  // transport hops its commands miss their ticks; the other joints stay on time. (Its loop p50 is
  // about 0.9 T + one round trip: 984 us on a quiet machine with a 65-85 us floor, more under
  // load; the test asserts the loop contains the slowed hop, not a figure above T.)
  const auto out = fresh_dir("slow");
  const auto r =
      run("bench latency --duration 3 --domain 213 --pingpong-count 500 --no-plots "
          "--slow-agent 2:900 --out " +
          out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = read_json(out / "latency.json");
  const auto& a = j["analysis"];
  EXPECT_EQ(a["monotonic_violations"], 0) << a["first_violations"].dump();
  const auto& slow = a["per_joint"][1];
  ASSERT_EQ(slow["joint"], 2);
  const double slow_compute = slow["agent_compute_us"]["p50"].get<double>();
  EXPECT_GE(slow_compute, 900.0);
  EXPECT_LT(slow_compute, 2000.0);  // the busy wait plus scheduling delays under load
  EXPECT_GT(slow["loop_us"]["p50"].get<double>(), slow_compute);
  const int ticks = a["ticks"].get<int>();
  EXPECT_GT(slow["deadline_misses"].get<int>(), ticks * 3 / 4);
  EXPECT_GT(a["missed_ticks"].get<int>(), ticks / 2);
  // The plant's own count agrees: joint 2 missed most of its ticks.
  EXPECT_GT(j["plant"]["missed_commands_per_joint"][1].get<int>(), ticks / 2);
  // The other agents compute as fast as ever. On this 2-core machine the busy-waiting agent takes
  // most of a core, so the others' loops slow down too and some of their commands miss as well,
  // but clearly fewer than the slowed joint's.
  const int slow_misses = slow["deadline_misses"].get<int>();
  for (int i : {0, 2, 3}) {
    const auto& pj = a["per_joint"][i];
    SCOPED_TRACE(pj.dump());
    EXPECT_LT(pj["agent_compute_us"]["p50"].get<double>(), slow_compute / 3);
    EXPECT_LT(pj["deadline_misses"].get<int>(), slow_misses * 2 / 3);
  }
  fs::remove_all(out);
}

// One definition of the loop latency (state published -> command received by the plant, over the
// joint-ticks whose four hop stamps are known; type-7 percentiles): the plant's own JSON summary
// (phases/1_step.plant.json), the run's summary.json and latency.json give the same figures for
// the same trace, to the last bit (each is computed from the same samples in the same order, and
// the trace round-trips bit for bit through its CSV).
// The run uses `--integrator arkode-erk`: it reaches the plant (its summary names it), and
// latency.json carries the plant's own account of what ran.
TEST_F(BenchLatency, PlantSummaryRunSummaryAndLatencyJsonAgreeOnTheLoopLatency) {
  const auto out = fresh_dir("agree");
  const auto r =
      run("bench latency --duration 3 --domain 214 --pingpong-count 200 --no-plots "
          "--integrator arkode-erk --quiet --out " +
          out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_json(out / "latency.json")["plant"]["integrator"]["name"], "arkode-erk");
  EXPECT_EQ(read_json(out / "phases" / "1_step.plant.json")["integrator"]["name"], "arkode-erk");
  const auto latency = read_json(out / "latency.json")["analysis"]["all_joints"]["loop_us"];
  const auto summary = read_json(out / "summary.json")["latency_us"];
  const auto plant = read_json(out / "phases" / "1_step.plant.json")["latency_us"];
  ASSERT_GT(latency["count"].get<int>(), 3000 * 4 * 9 / 10) << latency.dump();
  for (const char* k : {"count", "p50", "p99"}) {
    SCOPED_TRACE(k);
    EXPECT_EQ(summary[k], latency[k])
        << "summary.json " << summary.dump() << "\nlatency.json " << latency.dump();
    EXPECT_EQ(plant[k], latency[k])
        << "plant.json " << plant.dump() << "\nlatency.json " << latency.dump();
  }
  fs::remove_all(out);
}

TEST_F(BenchLatency, BadOptionsAreRejectedWithTheOptionAndValue) {
  const auto out = fresh_dir("bad");
  struct Case {
    const char* args;
    const char* message;
  };
  for (const Case& c :
       {Case{"--transport tcp", "--transport"}, Case{"--reliability sometimes", "--reliability"},
        Case{"--duration -1", "--duration -1"}, Case{"--duration 0", "--duration 0"},
        Case{"--cpus 0-x", "--cpus '0-x'"}, Case{"--rt-priority 100", "--rt-priority 100"},
        Case{"--slow-agent 9", "--slow-agent '9'"}, Case{"--integrator euler", "euler"}}) {
    SCOPED_TRACE(c.args);
    const auto r =
        run(std::string("bench latency --domain 214 --out ") + out.string() + " " + c.args);
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message));
  }
  fs::remove_all(out);
}

}  // namespace
