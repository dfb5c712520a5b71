// `jointnet run` end to end: the real launcher starting the plant, 4 agents and the designer as
// separate processes over real DDS (own domain ids 191-196; 56 for the 7-joint arm), its outputs,
// Ctrl-C, bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "cli_test_support.hpp"
#include "domain_cleanup.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/dds/status_board.hpp"
#include "jointnet/dds/topics.hpp"
#include "jointnet/deploy/launcher/process.hpp"

namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;

const std::string kJointnet = std::string(JOINTNET_BINARY_DIR) + "/deploy/jointnet";

using cli_test::count_nodes;
using cli_test::read_json;
using cli_test::wait_until;
using namespace std::chrono_literals;

fs::path fresh_dir(const std::string& name) { return cli_test::fresh_dir("jointnet_run", name); }

cli_test::CommandResult run(const std::string& args) {
  return cli_test::run_command(kJointnet + " " + args);
}

/// The agents' AgentStatus on a run's domain, as a participant of the test sees them: the way to
/// know that a launched loop is running (every agent reports ticks) without sleeping.
class AgentWatch {
 public:
  AgentWatch(int domain, int n)
      : participant_({"jointnet-test-watch", domain}), status_(participant_, n), board_(n) {}
  /// True once every agent reported a tick beyond `tick` (waits up to `timeout`).
  bool wait_for_ticks(std::uint64_t tick, std::chrono::milliseconds timeout) {
    return wait_until(
        [&] {
          jointnet::dds::Received<jointnet::dds::StatusSample> s;
          std::uint16_t topic = 0;
          while (status_.take(s, &topic)) board_.update(s.value, topic);
          return board_.all(
              [&](const jointnet::dds::StatusSample& st) { return st.last_tick > tick; });
        },
        timeout);
  }

 private:
  jointnet::dds::Participant participant_;
  jointnet::dds::JointReaders<jointnet::dds::StatusTopic> status_;
  jointnet::dds::StatusBoard board_;
};

/// Starts `jointnet run ARGS` as a child process with its output in a log.
std::unique_ptr<jointnet::deploy::ChildProcess> start_run(const std::vector<std::string>& args,
                                                          const std::string& tag) {
  std::vector<std::string> argv{kJointnet, "run"};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<jointnet::deploy::ChildProcess>(
      "jointnet run", argv,
      fs::temp_directory_path() /
          ("jointnet_run_" + tag + "_" + std::to_string(::getpid()) + ".log"));
}

TEST(JointnetRun, PaperExperimentInLockstepPassesEveryCheck) {
  const auto out = fresh_dir("paper");
  const auto r = run("run --mode lockstep --experiment paper --domain 191 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(
      r.output,
      HasSubstr("checks: stable yes, every step settled (2%) yes, voltage under the limit yes"));
  const auto s = read_json(out / "summary.json");
  EXPECT_EQ(s["mode"], "lockstep");
  EXPECT_EQ(s["experiment"], "paper");
  EXPECT_EQ(s["ticks"].get<int>(), 31000);
  EXPECT_GT(s["realtime_factor"].get<double>(), 0.0);
  EXPECT_EQ(s["missed_ticks"].get<int>(), 0);
  ASSERT_EQ(s["joints"].size(), 4u);
  for (const auto& j : s["joints"]) {
    SCOPED_TRACE(j.dump());
    EXPECT_TRUE(j["step"]["settled"].get<bool>());
    for (const char* k : {"rise_time_s", "overshoot_pct", "settling_time_s",
                          "steady_state_error_rad", "max_abs_u_v"}) {
      EXPECT_TRUE(j["step"][k].is_number()) << k;
    }
    EXPECT_LT(j["step"]["max_abs_u_v"].get<double>(), 24.0);
    for (const char* k : {"gain_db", "phase_deg", "rms_error_rad"})
      EXPECT_TRUE(j["sine"][k].is_number()) << k;
  }
  EXPECT_TRUE(s["checks"]["passed"].get<bool>());
  // Outputs: the merged trace (a row per tick), a plot per experiment and joint, the report.
  std::ifstream trace(out / "trace.csv");
  std::string line;
  std::getline(trace, line);
  EXPECT_EQ(line.rfind("phase,tick,t,r1,q1,th1,m_q1,m_th1,u1,", 0), 0u);
  int rows = 0;
  while (std::getline(trace, line)) ++rows;
  EXPECT_EQ(rows, 31000);
  for (const char* png : {"step_j1_j1.png", "step_j4_j4.png", "sine_j1.png", "sine_j4.png"}) {
    EXPECT_TRUE(fs::exists(out / png) || !fs::exists("/usr/bin/python3")) << png;
  }
  EXPECT_TRUE(fs::exists(out / "report.md"));
  // Where the run's wall time went (issue 14, target 5): its stages in order, design to report.
  ASSERT_TRUE(s["timeline_s"].is_array()) << s.dump();
  std::vector<std::string> stages;
  double last = 0.0;
  for (const auto& m : s["timeline_s"]) {
    stages.push_back(m["what"].get<std::string>());
    EXPECT_GE(m["at_s"].get<double>(), last) << m.dump();
    last = m["at_s"].get<double>();
  }
  for (const char* stage :
       {"gains designed", "launcher ready", "processes started", "phase 1 ready", "phase 5 summary",
        "processes stopped", "launcher closed", "summary and trace written", "report written"})
    EXPECT_NE(std::find(stages.begin(), stages.end(), stage), stages.end()) << stage;
  EXPECT_GE(last, s["launcher_wall_s"].get<double>());
  EXPECT_FALSE(fs::exists(out / "logs" / "plot.start"));
  EXPECT_EQ(count_nodes(191), 0);
  fs::remove_all(out);
}

// Issue 14, target 5: a lockstep run's phases with one set of processes (one plant process
// running a session per phase, the agents and the designer kept) give exactly the trace of fresh
// processes per phase: every agent takes over at the new session's drive voltage as a fresh one
// does. A 2-joint chain keeps it short (3 phases of 4 s); its checks are not the point here.
TEST(JointnetRun, OneSetOfProcessesGivesTheTraceOfFreshProcessesPerPhase) {
  std::map<std::string, std::vector<std::string>> rows;
  for (const auto& [mode, domain] : {std::pair{"once", 230}, std::pair{"per-phase", 229}}) {
    const auto out = fresh_dir(std::string("processes_") + mode);
    const auto r =
        run("run --robot chain:2 --mode lockstep --experiment paper --duration 4 "
            "--no-plots --processes " +
            std::string(mode) + " --domain " + std::to_string(domain) + " --out " + out.string());
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 6) << mode << ": " << r.output;
    EXPECT_THAT(r.output, HasSubstr(std::string(mode) == "once" ? "designer for every phase"
                                                                : "designer per phase;"));
    const auto s = read_json(out / "summary.json");
    EXPECT_EQ(s["processes"], mode);
    EXPECT_EQ(s["ticks"].get<int>(), 12000);
    std::ifstream trace(out / "trace.csv");
    for (std::string line; std::getline(trace, line);) rows[mode].push_back(line);
    if (std::string(mode) == "once") {  // one plant process, three sessions
      const auto plant_lines = [&] {
        std::ifstream in(out / "phases" / "plant.json");
        std::vector<nlohmann::json> v;
        for (std::string line; std::getline(in, line);)
          if (!line.empty()) v.push_back(nlohmann::json::parse(line));
        return v;
      }();
      ASSERT_EQ(plant_lines.size(), 3u);
      std::set<std::uint64_t> sessions;
      for (std::size_t p = 0; p < 3; ++p) {
        EXPECT_EQ(plant_lines[p]["phase"], p + 1);
        EXPECT_EQ(plant_lines[p]["ticks"], 4000);
        EXPECT_EQ(plant_lines[p]["participant_rebuilds"], 0);
        sessions.insert(plant_lines[p]["session_id"].get<std::uint64_t>());
      }
      EXPECT_EQ(sessions.size(), 3u);
    }
    EXPECT_EQ(count_nodes(domain), 0);
    fs::remove_all(out);
  }
  ASSERT_EQ(rows["once"].size(), 12001u);
  ASSERT_EQ(rows["once"].size(), rows["per-phase"].size());
  for (std::size_t i = 0; i < rows["once"].size(); ++i)
    ASSERT_EQ(rows["once"][i], rows["per-phase"][i]) << "trace.csv line " << i + 1;
}

TEST(JointnetRun, BadProcessesValuesAreRefusedNamingTheOption) {
  const auto bad = run("run --mode lockstep --processes twice --domain 229 --out " +
                       fresh_dir("processes_bad").string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("--processes"));
  EXPECT_THAT(bad.output, HasSubstr("twice"));
  const auto realtime = run("run --mode realtime --processes once --domain 229 --out " +
                            fresh_dir("processes_rt").string());
  EXPECT_EQ(realtime.exit_code, 1) << realtime.output;
  EXPECT_THAT(realtime.output, HasSubstr("--processes once: only for a lockstep run"));
  EXPECT_EQ(count_nodes(229), 0);
}

// A design with the integrator on the link position (integrator_on: link_position in the robot
// YAML's design: section) must reach the agents as such: the gains file the run writes says so,
// and the link then settles on its reference (with the motor-position integrator it stays off by
// the spring's gravity deflection, about 20 mrad on joint 1 after a 10 degree step). Before the
// one gain-set function, the launcher wrote its design without integrator_on and every agent
// integrated the motor position.
TEST(JointnetRun, LinkPositionDesignReachesTheAgentsAsALinkIntegrator) {
  const auto out = fresh_dir("link_integrator");
  fs::create_directories(out);
  const fs::path models = fs::path(JOINTNET_SOURCE_DIR) / "models";
  std::ifstream in(models / "compact_arm.yaml");
  std::stringstream yaml;
  yaml << in.rdbuf();
  std::string text = yaml.str();
  const std::string motor = "integrator_on: motor_position";
  ASSERT_NE(text.find(motor), std::string::npos);
  text.replace(text.find(motor), motor.size(), "integrator_on: link_position");
  const std::string urdf = "urdf: compact_arm.urdf";
  ASSERT_NE(text.find(urdf), std::string::npos);
  text.replace(text.find(urdf), urdf.size(), "urdf: " + (models / "compact_arm.urdf").string());
  const fs::path robot = out / "link_arm.yaml";
  std::ofstream(robot) << text;
  const auto r =
      run("run --mode lockstep --experiment step --duration 4 --no-plots --domain 196 "
          "--robot " +
          robot.string() + " --out " + (out / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream gains(out / "run" / "gains.yaml");
  std::stringstream g;
  g << gains.rdbuf();
  EXPECT_THAT(g.str(), HasSubstr("integrator_on: link_position"));
  const auto s = read_json(out / "run" / "summary.json");
  ASSERT_EQ(s["joints"].size(), 4u);
  for (const auto& j : s["joints"]) {
    SCOPED_TRACE(j.dump());
    EXPECT_LT(std::abs(j["step"]["steady_state_error_rad"].get<double>()), 0.005);
  }
  EXPECT_EQ(count_nodes(196), 0);
  fs::remove_all(out);
}

// The 7-joint series-elastic arm (models/lbr_sea7.yaml, issue 13 part 4) end to end: 7 agents, a
// step on every joint at once, every check passed. Kept short for CI (lockstep, 4 s); the paper
// experiment in lockstep and realtime, with both methods, is in bench/RESULTS.md. Structured-H2:
// the LMI's gains on this arm leave a slow mode that needs more than the 2 s this window gives
// joint 4 (bench/RESULTS.md, "7-joint arm").
TEST(JointnetRun, SevenJointArmPassesEveryCheckInLockstep) {
  const auto out = fresh_dir("seven_joints");
  const std::string robot = std::string(JOINTNET_SOURCE_DIR) + "/models/lbr_sea7.yaml";
  const auto r =
      run("run --mode lockstep --experiment step --duration 4 --no-plots --domain 56 "
          "--design-method structured-h2 --robot " +
          robot + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("7 agents"));
  EXPECT_THAT(r.output, HasSubstr("of 48 V"));
  const auto s = read_json(out / "summary.json");
  EXPECT_EQ(s["ticks"].get<int>(), 4000);
  ASSERT_EQ(s["joints"].size(), 7u);
  ASSERT_EQ(s["voltage_limit_v"].size(), 7u);
  for (const auto& j : s["joints"]) {
    SCOPED_TRACE(j.dump());
    EXPECT_TRUE(j["step"]["settled"].get<bool>());
    EXPECT_GT(j["step"]["rise_time_s"].get<double>(), 0.0);
    EXPECT_LT(j["step"]["overshoot_pct"].get<double>(), 20.0);
    EXPECT_LT(j["step"]["max_abs_u_v"].get<double>(), 48.0);
  }
  for (const char* c : {"stable", "settled", "under_voltage_limit", "only_designer_versions"})
    EXPECT_TRUE(s["checks"][c].get<bool>()) << c;
  EXPECT_TRUE(s["checks"]["passed"].get<bool>());
  std::ifstream gains(out / "gains.yaml");
  std::stringstream g;
  g << gains.rdbuf();
  EXPECT_THAT(g.str(), HasSubstr("robot: lbr_sea7"));
  EXPECT_THAT(g.str(), HasSubstr("{joint: 7,"));
  EXPECT_EQ(count_nodes(56), 0);
  fs::remove_all(out);
}

TEST(JointnetRun, ShortRealtimeRunReportsLatencyPercentiles) {
  const auto out = fresh_dir("rt");
  const auto r =
      run("run --mode realtime --experiment step --duration 3 --domain 192 --no-plots --out " +
          out.string());
  // The run completes; whether every step settles in 3 s of realtime on a busy machine is the
  // check's business (exit kChecksFailed), not a crash.
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == cli_test::code(jointnet::ExitCode::kChecksFailed))
      << r.output;
  const auto s = read_json(out / "summary.json");
  EXPECT_EQ(s["mode"], "realtime");
  ASSERT_TRUE(s.contains("latency_us")) << s.dump();
  const auto& l = s["latency_us"];
  EXPECT_GT(l["p50"].get<double>(), 0.0);
  EXPECT_LE(l["p50"].get<double>(), l["p99"].get<double>());
  EXPECT_LE(l["p99"].get<double>(), l["p999"].get<double>());
  EXPECT_LE(l["p999"].get<double>(), l["max"].get<double>());
  EXPECT_GT(l["count"].get<int>(), 3000 * 4 / 2);
  EXPECT_TRUE(s["checks"].contains("stable"));
  EXPECT_THAT(r.output, HasSubstr("loop latency"));
  EXPECT_EQ(count_nodes(192), 0);
  fs::remove_all(out);
}

TEST(JointnetRun, CtrlCStopsEveryProcess) {
  const auto out = fresh_dir("sigint");
  AgentWatch watch(193, 4);
  const auto launcher = start_run({"--mode", "lockstep", "--experiment", "paper", "--domain", "193",
                                   "--no-plots", "--out", out.string()},
                                  "sigint");
  // Wait until the first phase's loop is running: every agent reports ticks.
  ASSERT_TRUE(watch.wait_for_ticks(100, 60s) || launcher->poll()) << launcher->log_tail();
  ASSERT_FALSE(launcher->poll()) << launcher->log_tail();
  ::kill(launcher->pid(), SIGINT);
  const auto rc = launcher->wait_for(20s);
  ASSERT_TRUE(rc.has_value()) << "the launcher did not stop on SIGINT";
  EXPECT_EQ(*rc, cli_test::code(jointnet::ExitCode::kInterrupted)) << launcher->log_tail();
  EXPECT_THAT(launcher->log_tail(), HasSubstr("interrupted"));
  EXPECT_EQ(count_nodes(193), 0);
  fs::remove_all(out);
}

// A launcher that dies without cleaning up (SIGKILL, a crash) must not leave its nodes running
// on the domain, where they would talk to the next run: they get SIGTERM with the launcher.
TEST(JointnetRun, KilledLauncherLeavesNoNodeBehind) {
  // Ends after the launcher object: its SHM ports and its claim of domain 195 (~DomainClaim never
  // ran in the killed launcher).
  const cli_test::DomainCleanup cleanup{195};
  const auto out = fresh_dir("sigkill");
  AgentWatch watch(195, 4);
  const auto launcher = start_run({"--mode", "lockstep", "--experiment", "step", "--duration", "30",
                                   "--domain", "195", "--no-plots", "--out", out.string()},
                                  "sigkill");
  ASSERT_TRUE(watch.wait_for_ticks(100, 60s) || launcher->poll()) << launcher->log_tail();
  ASSERT_FALSE(launcher->poll()) << launcher->log_tail();
  EXPECT_EQ(count_nodes(195), 6);    // 4 agents, the designer and the plant run
  ::kill(launcher->pid(), SIGKILL);  // the launcher only: each node is in its own process group
  ASSERT_TRUE(launcher->wait_for(10s).has_value());
  // SIGTERM, then each node's own clean shutdown.
  EXPECT_TRUE(wait_until([] { return count_nodes(195) == 0; }, 10s, 100ms))
      << "nodes still running 10 s after the launcher was killed: " << count_nodes(195);
  jointnet::dds::clean_shm();
  fs::remove_all(out);
}

// `--integrator` reaches jointnet-plant (issue 14): ARKODE's explicit RK4 does exactly one step
// and four right-hand sides per 1 ms sample, which CVODE (adaptive) never does.
TEST(JointnetRun, TheIntegratorOptionReachesThePlant) {
  const auto out = fresh_dir("integrator");
  const auto r =
      run("run --mode lockstep --experiment step --duration 3 --no-plots --integrator arkode-erk "
          "--domain 199 --out " +
          out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::size_t phases = 0;
  for (const auto& e : fs::directory_iterator(out / "phases")) {
    if (e.path().string().find(".plant.json") == std::string::npos) continue;
    ++phases;
    const auto p = read_json(e.path());
    SCOPED_TRACE(e.path().string());
    const long ticks = p["ticks"].get<long>();
    ASSERT_GT(ticks, 0);
    // One step per integrated sample (the last tick may end the run un-integrated).
    EXPECT_EQ(p["integrator"]["name"], "arkode-erk");
    const long steps = p["integrator"]["steps"].get<long>();
    EXPECT_GE(steps, ticks - 1);
    EXPECT_LE(steps, ticks);
    EXPECT_EQ(p["integrator"]["rhs_evals"].get<long>(), 4 * steps);
  }
  EXPECT_GT(phases, 0u);
  EXPECT_EQ(count_nodes(199), 0);
  fs::remove_all(out);
}

TEST(JointnetRun, BadInputGetsAClearError) {
  const auto out = fresh_dir("bad");
  fs::create_directories(out);
  std::ofstream(out / "exp.yaml")
      << "phases:\n  - duration_s: 3\n    references: [{joint: 9, kind: step}]\n";
  auto r = run("run --mode lockstep --domain 194 --experiment " + (out / "exp.yaml").string() +
               " --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("phases[0].references[0].joint"));
  r = run("run --mode sideways --domain 194 --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--mode 'sideways'"));
  r = run("run --experiment bogus --domain 194 --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("unknown experiment 'bogus'"));
  r = run("run --integrator rk45 --domain 194 --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--integrator 'rk45' must be cvode or arkode-erk"));
  // session 9's `auto` is gone (it lowered the event thread in lockstep: a Fast DDS 2.9 race)
  r = run("run --dds-event-thread auto --domain 194 --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 64);
  EXPECT_THAT(r.output, HasSubstr("--dds-event-thread: auto not in {keep,low}"));
  r = run("run --gains /nonexistent/gains.yaml --domain 194 --out " + (out / "o").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/gains.yaml"));
  EXPECT_EQ(count_nodes(194), 0);
  fs::remove_all(out);
}

}  // namespace
