// Unit tests of the latency analysis (jointnet/deploy/latency.hpp) on synthetic traces whose
// timestamps are known, of the trace's tick-timing columns, and of the real-time hygiene helper
// (jointnet/dds/realtime.hpp): parsing, what succeeds, and the refusal path reported (not thrown).
#include <pwd.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "jointnet/deploy/analysis/latency.hpp"
#include "jointnet/deploy/analysis/metrics.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/realtime.hpp"

namespace jointnet::deploy {
namespace {

using ::testing::HasSubstr;
constexpr std::int64_t kT = 1'000'000;  // 1 ms in ns
constexpr std::int64_t kStart = 5'000'000'000;

// A realtime trace of `ticks` ticks and `n` joints where every hop of joint i (0-based) takes
// out = 50 + 10 i µs, compute = 20 µs, back = 40 µs, and tick k wakes `late(k)` µs late.
deploy::Trace synthetic(int n, std::size_t ticks, std::int64_t (*late_us)(std::size_t)) {
  deploy::Trace tr;
  tr.allocate(n, 1e-3, ticks, true);
  tr.rows = ticks;
  for (std::size_t k = 0; k < ticks; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    tr.tick[k] = k;
    tr.time_s[k] = static_cast<double>(k) * 1e-3;
    tr.tick_ideal_ns[k] = kStart + static_cast<std::int64_t>(k) * kT;
    tr.tick_wake_ns[k] = tr.tick_ideal_ns[k] + late_us(k) * 1000;
    for (int i = 0; i < n; ++i) {
      const std::int64_t sp = tr.tick_wake_ns[k] + 5'000 + i * 1'000;
      const std::int64_t ar = sp + (50 + 10 * i) * 1000;
      const std::int64_t ap = ar + 20'000;
      const std::int64_t pr = ap + 40'000;
      tr.state_publish_ns(r, i) = sp;
      tr.agent_receive_ns(r, i) = ar;
      tr.agent_publish_ns(r, i) = ap;
      tr.plant_receive_ns(r, i) = pr;
      tr.apply_offset_s(r, i) = static_cast<double>(pr - tr.tick_ideal_ns[k]) * 1e-9;
    }
  }
  return tr;
}

std::int64_t on_time(std::size_t) { return 10; }
std::int64_t alternating(std::size_t k) { return k % 2 == 0 ? 10 : 30; }

TEST(Percentiles, KnownSamplesMatchTheType7Definition) {
  std::vector<double> v(100);
  std::iota(v.begin(), v.end(), 1.0);  // 1..100, shuffled order must not matter
  std::swap(v[3], v[97]);
  const Percentiles p = percentiles(v);
  EXPECT_EQ(p.count, 100u);
  EXPECT_DOUBLE_EQ(p.p50, 50.5);  // numpy.percentile(range(1,101), 50)
  EXPECT_DOUBLE_EQ(p.p90, 90.1);
  EXPECT_DOUBLE_EQ(p.p99, 99.01);
  EXPECT_NEAR(p.p999, 99.901, 1e-9);
  EXPECT_DOUBLE_EQ(p.max, 100.0);
  EXPECT_DOUBLE_EQ(percentile({7.0}, 99.9), 7.0);
  EXPECT_DOUBLE_EQ(percentile({1.0, 3.0}, 50), 2.0);
  const nlohmann::json empty = to_json(percentiles({}));
  EXPECT_EQ(empty["count"], 0);
  EXPECT_TRUE(empty["p50"].is_null());
}

TEST(LatencyAnalysis, HopsAreTheKnownDifferencesAndTheLoopTheirSum) {
  const auto tr = synthetic(3, 200, on_time);
  const LatencyAnalysis a = analyze_latency(tr);
  EXPECT_EQ(a.joints, 3);
  EXPECT_EQ(a.ticks, 200u);
  ASSERT_EQ(a.per_joint.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const HopLatency& h = a.per_joint[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(h.plant_to_agent_us.p50, 50.0 + 10 * i);
    EXPECT_DOUBLE_EQ(h.plant_to_agent_us.max, 50.0 + 10 * i);
    EXPECT_DOUBLE_EQ(h.agent_compute_us.p99, 20.0);
    EXPECT_DOUBLE_EQ(h.agent_to_plant_us.p999, 40.0);
    EXPECT_DOUBLE_EQ(h.loop_us.p50, 110.0 + 10 * i);
    EXPECT_EQ(h.loop_us.count, 200u);
  }
  EXPECT_EQ(a.all.loop_us.count, 600u);
  EXPECT_DOUBLE_EQ(a.all.loop_us.p50, 120.0);  // pooled: 110, 120, 130 equally often
  EXPECT_DOUBLE_EQ(a.all.loop_us.max, 130.0);
  EXPECT_EQ(a.monotonic_violations, 0u);
  EXPECT_EQ(a.deadline_misses, 0u);
  EXPECT_EQ(a.missed_ticks, 0u);
  EXPECT_DOUBLE_EQ(a.tick.start_lateness_us.p50, 10.0);
  EXPECT_DOUBLE_EQ(a.tick.period_mean_us, 1000.0);
  EXPECT_NEAR(a.tick.period_stddev_us, 0.0, 1e-9);
  EXPECT_EQ(a.tick.overruns, 0u);
  for (const JointLoss& L : a.loss) {
    EXPECT_EQ(L.states_published, 200u);
    EXPECT_EQ(L.commands_received, 200u);
    EXPECT_EQ(L.commands_missing, 0u);
    EXPECT_FALSE(L.states_lost.has_value());
  }
}

TEST(LatencyAnalysis, PeriodJitterOfAlternatingWakeUps) {
  // Wake-ups alternate 10 / 30 µs late: periods alternate 1020 / 980 µs.
  const LatencyAnalysis a = analyze_latency(synthetic(1, 101, alternating));
  EXPECT_DOUBLE_EQ(a.tick.period_min_us, 980.0);
  EXPECT_DOUBLE_EQ(a.tick.period_us.max, 1020.0);
  EXPECT_NEAR(a.tick.period_mean_us, 1000.0, 1e-9);
  EXPECT_NEAR(a.tick.period_stddev_us, 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(a.tick.period_error_us.p50, 20.0);
  EXPECT_DOUBLE_EQ(a.tick.start_lateness_us.max, 30.0);
}

TEST(LatencyAnalysis, MissingAndLateCommandsAreDeadlineMissesAndLossesAreCounted) {
  auto tr = synthetic(2, 50, on_time);
  // Tick 7, joint 2: the command never reached the plant.
  tr.plant_receive_ns(7, 1) = 0;
  // Tick 9, joint 1: it arrived 1.2 ms after the ideal start (after its tick ended).
  tr.plant_receive_ns(9, 0) = tr.tick_ideal_ns[9] + 1'200'000;
  // Tick 9, joint 2 as well: one missed tick, two joint-tick misses in it.
  tr.plant_receive_ns(9, 1) = tr.tick_ideal_ns[9] + 1'100'000;
  // Tick 20: the plant woke a whole period late (an overrun).
  tr.tick_wake_ns[20] = tr.tick_ideal_ns[20] + kT;
  for (int i = 0; i < 2; ++i) {  // keep the states after the wake
    tr.state_publish_ns(20, i) = tr.tick_wake_ns[20] + 1000;
    tr.agent_receive_ns(20, i) = tr.state_publish_ns(20, i) + 50'000;
    tr.agent_publish_ns(20, i) = tr.agent_receive_ns(20, i) + 20'000;
    tr.plant_receive_ns(20, i) = tr.agent_publish_ns(20, i) + 40'000;
  }
  // Ticks 30 and 31, joint 1: the state never reached the agent (so no command either).
  for (Eigen::Index k : {30, 31})
    tr.agent_receive_ns(k, 0) = tr.agent_publish_ns(k, 0) = tr.plant_receive_ns(k, 0) = 0;
  // The agents say: joint 1 received 48 of ticks 0..49 (2 states lost), joint 2 all 50 and
  // published 50 commands, one of which (tick 7) the plant never saw.
  const std::vector<AgentCounts> agents = {{48, 48, 49}, {50, 50, 49}};
  const LatencyAnalysis a = analyze_latency(tr, agents);
  // Joint 1: tick 9, tick 20 (received after tick 21 started), ticks 30 and 31.
  EXPECT_EQ(a.loss[0].deadline_misses, 4u);
  EXPECT_EQ(a.loss[1].deadline_misses, 3u);  // ticks 7, 9 and 20
  EXPECT_EQ(a.deadline_misses, 7u);
  EXPECT_EQ(a.missed_ticks, 5u);  // ticks 7, 9, 20, 30, 31
  EXPECT_EQ(a.loss[1].commands_missing, 1u);
  EXPECT_EQ(a.loss[1].commands_received, 49u);
  EXPECT_EQ(a.loss[0].commands_missing, 2u);
  EXPECT_EQ(*a.loss[0].states_lost, 2);
  EXPECT_EQ(*a.loss[0].commands_lost, 0);
  EXPECT_EQ(*a.loss[1].states_lost, 0);
  EXPECT_EQ(*a.loss[1].commands_lost, 1);
  EXPECT_EQ(a.tick.overruns, 1u);
  EXPECT_EQ(a.all.loop_us.count, 97u);  // the missing commands have no loop latency
  EXPECT_EQ(a.monotonic_violations, 0u);
  const nlohmann::json j = to_json(a);
  EXPECT_EQ(j["missed_ticks"], 5);
  EXPECT_EQ(j["per_joint"][0]["states_lost"], 2);
  EXPECT_DOUBLE_EQ(j["missed_ticks_pct"].get<double>(), 10.0);
}

TEST(LatencyAnalysis, OutOfOrderTimestampsAreReported) {
  auto tr = synthetic(2, 20, on_time);
  EXPECT_EQ(analyze_latency(tr).monotonic_violations, 0u);
  tr.agent_receive_ns(4, 1) = tr.state_publish_ns(4, 1) - 1;  // received before published
  tr.tick_wake_ns[12] = tr.tick_wake_ns[11];                  // did not advance
  const LatencyAnalysis a = analyze_latency(tr);
  EXPECT_GE(a.monotonic_violations, 2u);
  ASSERT_FALSE(a.first_violations.empty());
  EXPECT_THAT(a.first_violations.front(), HasSubstr("tick"));
  bool found = false;
  for (const auto& v : a.first_violations)
    found = found || v == "tick 4 joint 2: agent received before the state was published";
  EXPECT_TRUE(found);
}

TEST(LatencyAnalysis, RejectsTracesItCannotAnalyse) {
  deploy::Trace lockstep;
  lockstep.allocate(2, 1e-3, 10, false);
  lockstep.rows = 10;
  EXPECT_THROW(analyze_latency(lockstep), jointnet::ConfigError);
  auto tr = synthetic(2, 10, on_time);
  EXPECT_THROW(analyze_latency(tr, {AgentCounts{}}), jointnet::ConfigError);
  std::fill(tr.tick_wake_ns.begin(), tr.tick_wake_ns.end(), 0);  // an older plant's trace
  try {
    analyze_latency(tr);
    FAIL() << "no throw";
  } catch (const jointnet::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tick_wake_ns"));
  }
  deploy::Trace empty;
  empty.allocate(2, 1e-3, 0, true);
  EXPECT_THROW(analyze_latency(empty), jointnet::ConfigError);
}

TEST(TraceCsv, TickTimingColumnsRoundTrip) {
  const auto tr = synthetic(2, 30, alternating);
  const auto path = std::filesystem::path(::testing::TempDir()) / "jointnet_latency_trace.csv";
  deploy::write_trace_csv(path, tr);
  const deploy::Trace back = deploy::read_trace_csv(path);
  ASSERT_EQ(back.rows, 30u);
  EXPECT_EQ(back.tick_ideal_ns, tr.tick_ideal_ns);
  EXPECT_EQ(back.tick_wake_ns, tr.tick_wake_ns);
  const LatencyAnalysis a = analyze_latency(back), b = analyze_latency(tr);
  EXPECT_EQ(a.all.loop_us.p50, b.all.loop_us.p50);
  EXPECT_EQ(a.tick.period_stddev_us, b.tick.period_stddev_us);
  std::filesystem::remove(path);
}

// --- real-time hygiene ------------------------------------------------------------------------
TEST(Realtime, ParsesCpuLists) {
  EXPECT_EQ(node::parse_cpu_list("0"), (std::vector<int>{0}));
  EXPECT_EQ(node::parse_cpu_list("3,1,1"), (std::vector<int>{1, 3}));
  EXPECT_EQ(node::parse_cpu_list("0-2,5"), (std::vector<int>{0, 1, 2, 5}));
  for (const char* bad : {"", "a", "1,", "3-1", "-1", "0-x", "2000", "1 2"}) {
    SCOPED_TRACE(bad);
    try {
      node::parse_cpu_list(bad);
      FAIL() << "no throw";
    } catch (const jointnet::ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr("--cpus"));
    }
  }
  EXPECT_THROW(node::check_realtime_options({100, "", false}), jointnet::ConfigError);
  EXPECT_THROW(node::check_realtime_options({-1, "", false}), jointnet::ConfigError);
  EXPECT_NO_THROW(node::check_realtime_options({99, "0-1", true}));
}

TEST(Realtime, NothingRequestedNothingDone) {
  const node::RealtimeReport r = node::apply_realtime({});
  EXPECT_TRUE(r.items.empty());
  EXPECT_TRUE(r.all_ok());
  EXPECT_EQ(r.describe(), "real-time hygiene: none requested");
}

TEST(Realtime, AnImpossibleAffinityIsReportedNotThrown) {
  // CPU 1000 does not exist here: sched_setaffinity fails with EINVAL; the report says so.
  cpu_set_t before;
  ASSERT_EQ(sched_getaffinity(0, sizeof before, &before), 0);
  const node::RealtimeReport r = node::apply_realtime({0, "1000", false});
  ASSERT_EQ(r.items.size(), 1u);
  EXPECT_EQ(r.items[0].name, "affinity");
  EXPECT_FALSE(r.items[0].ok);
  EXPECT_THAT(r.items[0].error, HasSubstr("Invalid argument"));
  EXPECT_FALSE(r.all_ok());
  EXPECT_THAT(r.describe(), HasSubstr("FAILED"));
  EXPECT_THAT(r.describe(), HasSubstr("going on without it"));
  cpu_set_t after;
  ASSERT_EQ(sched_getaffinity(0, sizeof after, &after), 0);
  EXPECT_TRUE(CPU_EQUAL(&before, &after));
}

// In a child process: as root, every setting succeeds and takes effect; as an unprivileged user
// (the child drops to `nobody` when it can), SCHED_FIFO is refused with EPERM and reported with
// the reason. Exit code bit mask of what failed (0: all as expected).
int check_in_child(bool drop_privileges) {
  if (drop_privileges) {
    const passwd* nobody = getpwnam("nobody");
    if (nobody == nullptr || setgid(nobody->pw_gid) != 0 || setuid(nobody->pw_uid) != 0) return 64;
  }
  const node::RealtimeReport r = node::apply_realtime({10, "0", false});
  if (r.items.size() != 2) return 1;
  const node::RealtimeItem& aff = r.items[0];
  const node::RealtimeItem& fifo = r.items[1];
  if (aff.name != "affinity" || !aff.ok) return 2;
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) != 0 || CPU_COUNT(&set) != 1 || !CPU_ISSET(0, &set))
    return 4;
  if (fifo.name != "sched_fifo") return 8;
  if (drop_privileges) {
    if (fifo.ok || fifo.error.find("Operation not permitted") == std::string::npos ||
        fifo.error.find("CAP_SYS_NICE") == std::string::npos ||
        sched_getscheduler(0) != SCHED_OTHER)
      return 16;
  } else {
    sched_param p{};
    if (!fifo.ok || sched_getscheduler(0) != SCHED_FIFO || sched_getparam(0, &p) != 0 ||
        p.sched_priority != 10)
      return 32;
  }
  return 0;
}

int run_child(bool drop_privileges) {
  const pid_t pid = fork();
  if (pid == 0) _exit(check_in_child(drop_privileges));
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

// CAP_SYS_NICE (bit 23) in this process's effective set: root in a container usually lacks it.
bool has_cap_sys_nice() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("CapEff:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> 23) & 1U;
  }
  return false;
}

TEST(Realtime, AppliesWhatItMayAndReportsTheRefusalWithItsReason) {
  if (geteuid() != 0 || !has_cap_sys_nice()) {
    // Unprivileged already (or root without CAP_SYS_NICE, as in an unprivileged container): the
    // refusal path is the one this process takes.
    const node::RealtimeReport r = node::apply_realtime({10, "", false});
    ASSERT_EQ(r.items.size(), 1u);
    EXPECT_FALSE(r.items[0].ok);
    EXPECT_THAT(r.items[0].error, HasSubstr("Operation not permitted"));
    GTEST_SKIP() << "not root or no CAP_SYS_NICE: the privileged half is not tested";
  }
  EXPECT_EQ(run_child(false), 0) << "as root";
  const int unprivileged = run_child(true);
  if (unprivileged == 64) GTEST_SKIP() << "no user 'nobody' to drop to";
  EXPECT_EQ(unprivileged, 0) << "as nobody";
}

}  // namespace
}  // namespace jointnet::deploy
