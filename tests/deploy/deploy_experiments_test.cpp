// The pure parts of the experiments (jointnet/deploy/experiments/): the swap experiment's options,
// tick, source and summary section and the swap exit codes; the latency bench's QoS choices,
// test hook, ratios and table; the live swap's machine-readable line; the run's experiment
// choice and report.md.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "jointnet/deploy/analysis/latency.hpp"
#include "jointnet/deploy/experiments/latency_bench.hpp"
#include "jointnet/deploy/experiments/live_swap.hpp"
#include "jointnet/deploy/experiments/report.hpp"
#include "jointnet/deploy/experiments/run.hpp"
#include "jointnet/deploy/experiments/swap.hpp"
#include "jointnet/error.hpp"

namespace jointnet::deploy {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;

template <class F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

TEST(SwapExperiment, OptionsNeedATimeAndANewSet) {
  SwapSpec none;
  EXPECT_FALSE(none.requested());
  SwapSpec sw;
  sw.source.set = "Q5=2";
  EXPECT_TRUE(sw.requested());
  EXPECT_THAT(config_error([&] { validate(sw); }), HasSubstr("need --swap-at T"));
  sw.at_s = 0.0;
  EXPECT_THAT(config_error([&] { validate(sw); }), HasSubstr("--swap-at 0: expected a time > 0"));
  sw.at_s = 2.2;
  EXPECT_NO_THROW(validate(sw));
  SwapSpec no_set;
  no_set.at_s = 2.2;
  EXPECT_TRUE(no_set.requested());
  EXPECT_THAT(config_error([&] { validate(no_set); }), HasSubstr("--swap-at needs the new gains"));
}

TEST(SwapExperiment, TheActivationTickIsTheNearestTick) {
  EXPECT_EQ(swap_activation_tick(2.2, 1e-3), 2200u);
  EXPECT_EQ(swap_activation_tick(2.2004, 1e-3), 2200u);
  EXPECT_EQ(swap_activation_tick(0.0006, 1e-3), 1u);
  EXPECT_THAT(config_error([] { swap_activation_tick(0.0004, 1e-3); }), HasSubstr("before tick 1"));
}

TEST(SwapExperiment, TheSourceAndTheSummarySection) {
  EXPECT_EQ(swap_source_text({"new.yaml", "", ""}, "arm.yaml"), "new.yaml");
  EXPECT_EQ(swap_source_text({"", "", "Q5=2"}, "arm.yaml"), "arm.yaml with --set Q5=2");
  EXPECT_EQ(swap_source_text({"", "w.yaml", ""}, "arm.yaml"), "w.yaml");
  SwapSpec sw;
  sw.at_s = 2.2;
  sw.no_bumpless = true;
  const json s = swap_summary_json(sw, 2200, 1e-3, "new.yaml", {1, 2, 3, 4, 5},
                                   {{"step", 2, 2200, "committed"}});
  EXPECT_DOUBLE_EQ(s["at_s"].get<double>(), 2.2);
  EXPECT_EQ(s["activation_tick"], 2200);
  EXPECT_EQ(s["bumpless"], false);
  EXPECT_EQ(s["forced"], false);
  EXPECT_EQ(s["source"], "new.yaml");
  EXPECT_EQ(s["gains"].size(), 5u);
  ASSERT_EQ(s["phases"].size(), 1u);
  EXPECT_EQ(s["phases"][0]["phase"], "step");
  EXPECT_EQ(s["phases"][0]["version"], 2);
}

TEST(SwapExitCodes, AreTheDocumentedTwoToFive) {
  EXPECT_EQ(swap_exit_code(dds::SwapOutcome::kCommitted), ExitCode::kOk);
  EXPECT_EQ(to_int(swap_exit_code(dds::SwapOutcome::kRefused)), 2);
  EXPECT_EQ(to_int(swap_exit_code(dds::SwapOutcome::kAborted)), 3);
  EXPECT_EQ(to_int(swap_exit_code(dds::SwapOutcome::kLate)), 4);
  EXPECT_EQ(to_int(swap_exit_code(dds::SwapOutcome::kBusy)), 5);
  const SwapFailed f(dds::SwapOutcome::kAborted, "phase step: aborted");
  EXPECT_EQ(f.exit_code(), ExitCode::kSwapAborted);
  EXPECT_EQ(f.outcome(), dds::SwapOutcome::kAborted);
}

TEST(LiveSwap, TheMachineReadableLine) {
  LiveSwapResult r;
  r.loaded_ns = 10;
  r.checked_ns = 20;
  r.participant_ns = 30;
  r.designer_pdp_ns = 33;
  r.request_matched_ns = 35;
  r.reply_matched_ns = 36;
  LiveSwapAttempt a;
  a.reply.outcome = dds::SwapOutcome::kCommitted;
  a.reply.version = 3;
  a.reply.activation_tick = 1234;
  a.reply.commit_ns = 50;
  a.start_ns = 5;
  a.send_ns = 40;
  a.reply_ns = 60;
  EXPECT_EQ(swap_result_line(a, r),
            "swap_result outcome=committed version=3 activation_tick=1234 start_ns=5 loaded_ns=10 "
            "checked_ns=20 participant_ns=30 designer_pdp_ns=33 request_matched_ns=35 "
            "reply_matched_ns=36 send_ns=40 commit_ns=50 reply_ns=60");
  a.index = 1;  // a repeated swap: no set-up stamps
  EXPECT_EQ(swap_result_line(a, r),
            "swap_result outcome=committed version=3 activation_tick=1234 start_ns=5 send_ns=40 "
            "commit_ns=50 reply_ns=60");
}

TEST(LatencyBench, TransportAndReliabilityPickAProfileAndAVariant) {
  const auto c = [](const char* t, const char* r) {
    const QosChoice q = qos_choice(t, r);
    return q.profile + "/" + q.variant;
  };
  EXPECT_EQ(c("shm", "reliable"), "shm_only/reliable");
  EXPECT_EQ(c("shm", "best-effort"), "shm_only/best_effort");
  EXPECT_EQ(c("udp", "reliable"), "udp_only/reliable");
  EXPECT_EQ(c("udp", "best-effort"), "udp_only/best_effort");
  EXPECT_EQ(c("datasharing", "reliable"), "shm_only/datasharing");
  EXPECT_EQ(c("datasharing", "best-effort"), "shm_only/datasharing_best_effort");
  // Secure: shm_udp instead of shm_only (the handshake stall; the data still SHM).
  EXPECT_EQ(qos_choice("shm", "reliable", true).profile, "shm_udp");
  EXPECT_EQ(qos_choice("datasharing", "reliable", true).profile, "shm_udp");
  EXPECT_EQ(qos_choice("udp", "reliable", true).profile, "udp_only");
  EXPECT_THAT(config_error([] { qos_choice("tcp", "reliable"); }), HasSubstr("--transport 'tcp'"));
  EXPECT_THAT(config_error([] { qos_choice("shm", "sometimes"); }),
              HasSubstr("--reliability 'sometimes'"));
}

TEST(LatencyBench, TheSlowAgentHook) {
  EXPECT_EQ(parse_slow_agent("2:900", 4), (std::pair<int, int>{2, 900}));
  for (const char* bad : {"9", "2:", ":900", "2:9x", "x:900"})
    EXPECT_THAT(config_error([&] { parse_slow_agent(bad, 4); }),
                HasSubstr(std::string("--slow-agent '") + bad + "': expected JOINT:MICROSECONDS"));
  EXPECT_THAT(config_error([] { parse_slow_agent("5:900", 4); }), HasSubstr("joint must be 1..4"));
  EXPECT_THAT(config_error([] { parse_slow_agent("1:2000000", 4); }), HasSubstr("0..1000000 us"));
}

/// The message of validate() for the default options changed by `change`.
template <class F>
std::string bench_refusal(F change) {
  LatencyBenchOptions o;
  change(o);
  return config_error([&] { validate(o); });
}

TEST(LatencyBench, OptionsAreCheckedWithTheOptionAndValue) {
  const LatencyBenchOptions defaults;
  EXPECT_NO_THROW(validate(defaults));
  EXPECT_THAT(bench_refusal([](auto& o) { o.duration_s = -1; }), HasSubstr("--duration -1"));
  EXPECT_THAT(bench_refusal([](auto& o) { o.duration_s = 4000; }), HasSubstr("(0, 3600]"));
  EXPECT_THAT(bench_refusal([](auto& o) { o.realtime.cpus = "0-x"; }), HasSubstr("0-x"));
  EXPECT_THAT(bench_refusal([](auto& o) { o.slow_agent = "2"; }), HasSubstr("--slow-agent '2'"));
}

TEST(LatencyBench, TheRatioToTheFloorAndThePlantSection) {
  EXPECT_DOUBLE_EQ(latency_ratio(130.0, {{"p50", 100.0}}).get<double>(), 1.3);
  EXPECT_TRUE(latency_ratio(130.0, json::object()).is_null());
  EXPECT_TRUE(latency_ratio(std::nan(""), {{"p50", 100.0}}).is_null());
  EXPECT_TRUE(latency_ratio(130.0, {{"p50", nullptr}}).is_null());
  const json p = plant_section({{"missed_commands", 3}, {"latency_us", {{"p50", 200.0}}}});
  EXPECT_EQ(p["missed_commands"], 3);
  EXPECT_EQ(p["latency_us"]["p50"], 200.0);
  EXPECT_TRUE(p["tick_overruns"].is_null());
  EXPECT_TRUE(p["realtime"].is_array());
  EXPECT_TRUE(plant_section(json())["missed_commands"].is_null());  // no plant JSON at all
}

/// A latency.json as run_latency_bench writes it, from the analysis of a synthetic trace whose
/// every loop takes 110 µs.
json synthetic_report() {
  Trace tr;
  tr.allocate(2, 1e-3, 100, true);
  tr.rows = 100;
  for (std::size_t k = 0; k < tr.rows; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    tr.tick[k] = k;
    tr.time_s[k] = static_cast<double>(k) * 1e-3;
    tr.tick_ideal_ns[k] = 1'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    tr.tick_wake_ns[k] = tr.tick_ideal_ns[k] + 10'000;
    for (int i = 0; i < 2; ++i) {
      tr.state_publish_ns(r, i) = tr.tick_wake_ns[k] + 1'000;
      tr.agent_receive_ns(r, i) = tr.state_publish_ns(r, i) + 50'000;
      tr.agent_publish_ns(r, i) = tr.agent_receive_ns(r, i) + 20'000;
      tr.plant_receive_ns(r, i) = tr.agent_publish_ns(r, i) + 40'000;
    }
  }
  json r{{"transport", "shm"},
         {"reliability", "reliable"},
         {"profile", "shm_only"},
         {"qos_variant", "reliable"}};
  r["analysis"] = to_json(analyze_latency(tr, {{100, 100, 99}, {100, 100, 99}}));
  r["pingpong"] = {
      {"round_trips", 500},
      {"rtt_us",
       {{"p50", 100.0}, {"p90", 110.0}, {"p99", 120.0}, {"p999", 130.0}, {"max", 140.0}}}};
  r["pingpong_no_rt"] = r["pingpong"];
  r["plant"] = plant_section({{"missed_commands", 0}});
  r["loop_over_floor_p50"] = latency_ratio(110.0, r["pingpong"]["rtt_us"]);
  r["target_met"] = true;
  r["loop_over_floor_no_rt_p50"] = r["loop_over_floor_p50"];
  return r;
}

TEST(LatencyBench, TheTableHasEveryHopTheFloorAndTheRatio) {
  std::ostringstream os;
  print_latency_table(os, synthetic_report());
  const std::string t = os.str();
  EXPECT_THAT(t, HasSubstr("transport shm, reliable (profile shm_only, variant reliable), 100 "
                           "ticks, 2 joints"));
  EXPECT_THAT(t, HasSubstr("  loop                       110.0     110.0     110.0     110.0 "
                           "    110.0       200"));
  EXPECT_THAT(t, HasSubstr("  ping-pong RTT (floor)      100.0     110.0     120.0     130.0 "
                           "    140.0       500"));
  EXPECT_THAT(t, HasSubstr("loop p50 / ping-pong p50 = 1.10 (target <= 1.3: met)"));
  EXPECT_THAT(t, HasSubstr("missed ticks 0 (0.000 %)"));
  EXPECT_THAT(t, HasSubstr("real-time hygiene (plant): none requested"));
  EXPECT_THAT(t, ::testing::Not(HasSubstr("WARNING")));
}

// The floor of target 3 is bracketed: the mean of the ping-pongs before and after the loop, each
// ratio also shown (a lone ping-pong's p50 moves between runs on a shared machine).
TEST(LatencyBench, TheFloorIsTheMeanOfThePingPongsBeforeAndAfterTheLoop) {
  const nlohmann::json before = {{"p50", 100.0}}, after = {{"p50", 60.0}};
  EXPECT_DOUBLE_EQ(bracketed_floor(before, after)["p50"].get<double>(), 80.0);
  EXPECT_DOUBLE_EQ(bracketed_floor(before, nlohmann::json())["p50"].get<double>(), 100.0);
  EXPECT_TRUE(bracketed_floor(nlohmann::json(), nlohmann::json())["p50"].is_null());
  nlohmann::json r = synthetic_report();
  r["pingpong_after"] = {
      {"round_trips", 500},
      {"rtt_us", {{"p50", 60.0}, {"p90", 70.0}, {"p99", 80.0}, {"p999", 90.0}, {"max", 95.0}}}};
  r["loop_over_floor_p50"] =
      latency_ratio(110.0, bracketed_floor(r["pingpong"]["rtt_us"], r["pingpong_after"]["rtt_us"]));
  r["loop_over_floor_before_p50"] = latency_ratio(110.0, r["pingpong"]["rtt_us"]);
  r["loop_over_floor_after_p50"] = latency_ratio(110.0, r["pingpong_after"]["rtt_us"]);
  r["target_met"] = false;
  std::ostringstream os;
  print_latency_table(os, r);
  const std::string t = os.str();
  EXPECT_THAT(t, HasSubstr("  ping-pong RTT (after)       60.0      70.0      80.0      90.0 "
                           "     95.0       500"));
  EXPECT_THAT(t, HasSubstr("loop p50 / ping-pong p50 (the mean of before and after the loop) = "
                           "1.38 (target <= 1.3: NOT met); before 100.0 us: 1.10, after 60.0 us: "
                           "1.83"));
}

TEST(RunExperiment, TheExperimentIsABuiltInNameOrAYamlFile) {
  RunOptions o;
  o.experiment = "step";
  o.duration_s = 4.0;
  const Experiment e = experiment_for(o, 3, 1e-3);
  EXPECT_EQ(e.name, "step");
  ASSERT_EQ(e.phases.size(), 1u);
  EXPECT_DOUBLE_EQ(e.phases[0].duration_s, 4.0);
  const auto yaml = std::filesystem::temp_directory_path() /
                    ("jointnet_exp_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(yaml) << "experiment: mine\nphases:\n  - duration_s: 3\n";
  o.experiment = yaml.string();
  EXPECT_EQ(experiment_for(o, 3, 1e-3).name, "mine");
  std::filesystem::remove(yaml);
  o.experiment = "bogus";
  EXPECT_THROW(experiment_for(o, 3, 1e-3), jointnet::ConfigError);
}

TEST(RunReport, ReportMdHasTheTableTheSwapAndThePlots) {
  const json s = {{"experiment", "step"},
                  {"mode", "lockstep"},
                  {"ticks", 3000},
                  {"wall_s", 2.0},
                  {"realtime_factor", 1.5},
                  {"missed_ticks", 0},
                  {"max_abs_u_v", 3.5},
                  {"joints", json::array({{{"joint", 1},
                                           {"step",
                                            {{"rise_time_s", 0.2},
                                             {"overshoot_pct", 12.0},
                                             {"settling_time_s", 0.7},
                                             {"steady_state_error_rad", 0.0208},
                                             {"max_abs_u_v", 3.5}}}}})},
                  {"checks", {{"stable", true}, {"settled", true}, {"under_voltage_limit", false}}},
                  {"swap",
                   {{"at_s", 2.2},
                    {"activation_tick", 2200},
                    {"bumpless", true},
                    {"forced", false},
                    {"source", "new.yaml"}}}};
  const auto dir =
      std::filesystem::temp_directory_path() / ("jointnet_md_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_report_md(dir, s, {"step_j1.png"});
  std::ifstream in(dir / "report.md");
  std::stringstream md;
  md << in.rdbuf();
  EXPECT_THAT(md.str(), HasSubstr("# jointnet run: step (lockstep)"));
  EXPECT_THAT(md.str(), HasSubstr("     1 |           0.200           12.0          0.70"
                                  "            20.80         3.50 |"));
  EXPECT_THAT(md.str(), HasSubstr("voltage under the limit NO"));
  EXPECT_THAT(md.str(), HasSubstr("Live gain swap in every phase at t = 2.2 s (tick 2200), "
                                  "bumpless, new gains from new.yaml"));
  EXPECT_THAT(md.str(), HasSubstr("![step_j1.png](step_j1.png)"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace jointnet::deploy
