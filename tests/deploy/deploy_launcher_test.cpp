// The launcher's pure parts (jointnet/deploy/launcher/): the nodes' command lines built from
// typed options (what reaches each kind of node, and nothing through the environment), the
// checks of the launch options, the agents' readiness on typed AgentStatus fields in either
// order, the reference samples, the domain pick, the plot runner's refusal path and the table
// formatter.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "jointnet/dds/status_board.hpp"
#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/launcher/conductor.hpp"
#include "jointnet/deploy/launcher/launcher.hpp"
#include "jointnet/deploy/launcher/node_commands.hpp"
#include "jointnet/deploy/launcher/plot.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/deploy/launcher/references.hpp"
#include "jointnet/error.hpp"

namespace jointnet::deploy {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;
using Args = std::vector<std::string>;

/// The value after `flag` in `argv` ("" if the flag is absent).
std::string value_of(const Args& argv, const std::string& flag) {
  const auto it = std::find(argv.begin(), argv.end(), flag);
  return it == argv.end() || it + 1 == argv.end() ? std::string() : *(it + 1);
}
bool has(const Args& argv, const std::string& flag) {
  return std::find(argv.begin(), argv.end(), flag) != argv.end();
}

LaunchOptions bench_like() {
  LaunchOptions o;
  o.robot = "arm.yaml";
  o.mode = "realtime";
  o.nodes.qos_file = "q.xml";
  o.nodes.profile = "udp_only";
  o.nodes.qos_variant = "best_effort";
  o.nodes.realtime = {50, "0-1", true};
  o.impair_agents = "delay=3ms,topic=state";
  o.impair_plant = "loss=5%,topic=command";
  return o;
}

TEST(NodeCommands, AgentsGetTheSharedOptionsTheirImpairmentAndTheirHooks) {
  LaunchOptions o = bench_like();
  o.agent_args = {"--status-period-ms", "50"};
  o.agent_args_for = [](int joint) { return joint == 2 ? Args{"--test-delay-us", "900"} : Args{}; };
  const Args a = agent_command("/bin/jointnet-agent", o, 117, 2);
  EXPECT_EQ(a[0], "/bin/jointnet-agent");
  EXPECT_EQ(value_of(a, "--joint"), "2");
  EXPECT_EQ(value_of(a, "--domain"), "117");
  EXPECT_EQ(value_of(a, "--qos-file"), "q.xml");
  EXPECT_EQ(value_of(a, "--profile"), "udp_only");
  EXPECT_EQ(value_of(a, "--qos-variant"), "best_effort");
  EXPECT_EQ(value_of(a, "--impair"), "delay=3ms,topic=state");
  EXPECT_EQ(value_of(a, "--rt-priority"), "50");
  EXPECT_EQ(value_of(a, "--cpus"), "0-1");
  EXPECT_TRUE(has(a, "--mlockall"));
  EXPECT_EQ(value_of(a, "--status-period-ms"), "50");
  EXPECT_EQ(value_of(a, "--test-delay-us"), "900");
  EXPECT_FALSE(has(agent_command("/bin/jointnet-agent", o, 117, 1), "--test-delay-us"));
  EXPECT_FALSE(has(a, "--quiet"));
}

TEST(NodeCommands, ThePlantGetsItsRunTheSharedOptionsAndItsImpairment) {
  LaunchOptions o = bench_like();
  o.lockstep_timeout_ms = 750;
  o.ideal_sensors = true;
  o.plant_args = {"--discovery-timeout-ms", "800"};
  const Args p = plant_command("/bin/jointnet-plant", o, 117, 6.5, "/out/1_step.trace.csv");
  EXPECT_EQ(value_of(p, "--mode"), "realtime");
  EXPECT_EQ(value_of(p, "--duration"), "6.5");
  EXPECT_EQ(value_of(p, "--robot"), "arm.yaml");
  EXPECT_EQ(value_of(p, "--trace"), "/out/1_step.trace.csv");
  EXPECT_EQ(value_of(p, "--lockstep-timeout-ms"), "750");
  EXPECT_TRUE(has(p, "--require-gains"));
  EXPECT_TRUE(has(p, "--ideal-sensors"));
  EXPECT_TRUE(has(p, "--quiet"));
  EXPECT_EQ(value_of(p, "--domain"), "117");
  EXPECT_EQ(value_of(p, "--qos-variant"), "best_effort");
  EXPECT_EQ(value_of(p, "--impair"), "loss=5%,topic=command");
  EXPECT_EQ(value_of(p, "--rt-priority"), "50");
  EXPECT_EQ(value_of(p, "--discovery-timeout-ms"), "800");
}

TEST(NodeCommands, TheDesignerGetsNoLoopOrRealtimeFlags) {
  LaunchOptions o = bench_like();
  o.feedforward = 0.25;
  const Args d = designer_command("/bin/jointnet-designer", o, 117, "/out/gains.yaml");
  EXPECT_EQ(value_of(d, "--robot"), "arm.yaml");
  EXPECT_EQ(value_of(d, "--gains"), "/out/gains.yaml");
  EXPECT_EQ(value_of(d, "--feedforward"), "0.25");
  EXPECT_EQ(value_of(d, "--domain"), "117");
  EXPECT_EQ(value_of(d, "--qos-file"), "q.xml");
  EXPECT_EQ(value_of(d, "--profile"), "udp_only");
  for (const char* flag : {"--qos-variant", "--impair", "--rt-priority", "--cpus", "--mlockall"})
    EXPECT_FALSE(has(d, flag)) << flag;
  o.feedforward = 0.0;
  EXPECT_FALSE(has(designer_command("/bin/jointnet-designer", o, 117, "g"), "--feedforward"));
}

TEST(NodeCommands, NothingSetNothingPassedButTheDomain) {
  LaunchOptions o;
  o.robot = "arm.yaml";
  const Args a = agent_command("/bin/a", o, 3, 1);
  EXPECT_THAT(a, ElementsAre("/bin/a", "--joint", "1", "--domain", "3"));
  const Args p = plant_command("/bin/p", o, 3, 6.0, "t.csv");
  for (const char* flag : {"--qos-file", "--profile", "--qos-variant", "--impair", "--rt-priority"})
    EXPECT_FALSE(has(p, flag)) << flag;
}

// Fast DDS's event thread (dds/event_thread.hpp): kept by default in every mode (lowered, it
// widens a Fast DDS 2.9 race that aborted an agent when the plant left: CI, session 9), lowered
// in the agents and the plant only when asked; never the designer's.
TEST(NodeCommands, TheEventThreadIsLoweredOnlyWhenAsked) {
  LaunchOptions o;
  o.robot = "arm.yaml";
  for (const char* mode : {"lockstep", "realtime"}) {
    o.mode = mode;
    EXPECT_FALSE(has(agent_command("/bin/a", o, 3, 1), "--dds-event-thread")) << mode;
    EXPECT_FALSE(has(plant_command("/bin/p", o, 3, 6.0, "t.csv"), "--dds-event-thread")) << mode;
  }
  o.mode = "lockstep";
  o.nodes.dds_event_low = true;  // jointnet run --dds-event-thread low
  EXPECT_EQ(value_of(agent_command("/bin/a", o, 3, 1), "--dds-event-thread"), "low");
  EXPECT_EQ(value_of(plant_command("/bin/p", o, 3, 6.0, "t.csv"), "--dds-event-thread"), "low");
  EXPECT_FALSE(has(designer_command("/bin/d", o, 3, "g"), "--dds-event-thread"));
  o.mode = "realtime";
  o.nodes.realtime.rt_priority = 80;
  EXPECT_EQ(value_of(agent_command("/bin/a", o, 3, 2), "--dds-event-thread"), "low");
}

// How the launcher reads a node's status at stop: a node whose DDS teardown hung ends itself
// with status 10 (jointnet/dds/teardown.hpp), which is warned of, not counted as a failure. A
// real child that exits 10 on SIGTERM, as a hung node's watchdog makes it, is read so.
TEST(ChildProcess, ATeardownThatHungIsToldApartFromACleanStopAndAFailure) {
  using jointnet::deploy::stop_verdict;
  using jointnet::deploy::StopVerdict;
  EXPECT_EQ(stop_verdict(0), StopVerdict::kClean);
  EXPECT_EQ(stop_verdict(130), StopVerdict::kClean);
  EXPECT_EQ(stop_verdict(128 + SIGTERM), StopVerdict::kClean);
  EXPECT_EQ(stop_verdict(jointnet::to_int(jointnet::ExitCode::kTeardownHung)),
            StopVerdict::kTeardownHung);
  for (int failed : {1, 6, 9, 134, 128 + SIGKILL, -1})
    EXPECT_EQ(stop_verdict(failed), StopVerdict::kFailed) << failed;

  const auto log = std::filesystem::temp_directory_path() /
                   ("jointnet_teardown_hung_" + std::to_string(getpid()) + ".log");
  ChildProcess p("hung", {"/bin/sh", "-c", "trap 'exit 10' TERM; while :; do sleep 0.05; done"},
                 log);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the trap is set
  const int status = p.stop(std::chrono::milliseconds(3000));
  EXPECT_EQ(status, 10);
  EXPECT_EQ(stop_verdict(status), StopVerdict::kTeardownHung);
  std::filesystem::remove(log);
}

// A node that aborts in Fast DDS 2.9's lease-check race (dds/event_thread.hpp) is explained under
// its log tail, wherever in the log the assertion is; any other abort gets no such line.
TEST(ChildProcess, AKnownFastDdsAbortIsExplainedUnderTheLogTail) {
  const std::string assertion =
      "jointnet-agent: ./src/cpp/rtps/builtin/discovery/participant/PDP.cpp:1140: void "
      "eprosima::fastrtps::rtps::PDP::check_remote_participant_liveliness(eprosima::fastrtps::"
      "rtps::ParticipantProxyData*): Assertion `GUID_t::unknown() != remote_participant->m_guid' "
      "failed.";
  EXPECT_THAT(known_abort_hint(assertion), HasSubstr("Fast DDS 2.9's lease-check race"));
  EXPECT_EQ(known_abort_hint("[jointnet-agent 1] stopping on signal 15 after 8000 ticks"), "");
  EXPECT_EQ(known_abort_hint("jointnet-agent: x.cpp:1: f(): Assertion `p' failed."), "");

  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("jointnet_abort_hint_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const auto run = [&](const std::string& name, const std::string& script) {
    ChildProcess p(name, {"/bin/sh", "-c", script}, dir / (name + ".log"));
    const auto status = p.wait_for(std::chrono::seconds(10));
    EXPECT_EQ(status.value_or(-1), 134) << name;
    return p.log_tail(3);
  };
  // The assertion, then more lines than the tail keeps: the hint still comes.
  std::ofstream(dir / "assertion.txt") << assertion << "\n";
  const std::string raced = run("raced", "ulimit -c 0; cat '" + (dir / "assertion.txt").string() +
                                             "' >&2; for i in 1 2 3 4; do echo line $i >&2; done; "
                                             "kill -ABRT $$");
  EXPECT_THAT(raced, HasSubstr("line 4"));
  EXPECT_THAT(raced, Not(HasSubstr("PDP.cpp")));
  EXPECT_THAT(raced, HasSubstr("lease-check race"));
  EXPECT_THAT(raced, HasSubstr("--dds-event-thread low"));
  const std::string other = run("other", "ulimit -c 0; echo 'some other abort' >&2; kill -ABRT $$");
  EXPECT_THAT(other, HasSubstr("some other abort"));
  EXPECT_THAT(other, Not(HasSubstr("lease-check race")));
  fs::remove_all(dir);
}

/// Expects validate() to refuse the default options changed by `change`, naming `message`.
template <class F>
void expect_invalid(F change, const std::string& message) {
  LaunchOptions o;
  change(o);
  try {
    validate(o);
    FAIL() << "accepted; expected " << message;
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(message));
  }
}

TEST(LaunchOptionsValidate, NamesTheOptionAndTheValue) {
  const LaunchOptions defaults;
  EXPECT_NO_THROW(validate(defaults));
  expect_invalid([](auto& o) { o.mode = "sideways"; }, "--mode 'sideways'");
  expect_invalid([](auto& o) { o.feedforward = std::nan(""); }, "--feedforward");
  expect_invalid([](auto& o) { o.setup_timeout_s = 0; }, "--setup-timeout 0");
  expect_invalid([](auto& o) { o.lockstep_timeout_ms = -5; }, "--lockstep-timeout-ms -5");
  expect_invalid([](auto& o) { o.impair_plant = "delay=5"; }, "--impair-plant 'delay=5'");
  expect_invalid([](auto& o) { o.impair_agents = "lag=1ms"; }, "unknown key 'lag'");
  expect_invalid([](auto& o) { o.nodes.realtime.rt_priority = 100; }, "100");
}

dds::StatusSample status(int joint, std::uint32_t reference, std::uint32_t gains) {
  dds::StatusSample s;
  s.joint_id = static_cast<std::uint16_t>(joint);
  s.reference_version = reference;
  s.active_version = gains;
  s.message = "a note for people: reference v9 and whatever";  // never read
  return s;
}

TEST(AgentReadiness, DecidesOnTypedFieldsInEitherOrder) {
  // Reference then gains, or gains then reference: the latest status holds both.
  EXPECT_FALSE(agent_ready(status(1, 3, 0), 3));
  EXPECT_FALSE(agent_ready(status(1, 0, 1), 3));
  EXPECT_TRUE(agent_ready(status(1, 3, 1), 3));
  // Another phase's reference is not this one's, whatever the message says.
  EXPECT_FALSE(agent_ready(status(1, 2, 1), 3));
  EXPECT_FALSE(agent_ready(status(1, 9, 1), 3));
  dds::StatusBoard board(2);
  const auto ready = [](const dds::StatusSample& s) { return agent_ready(s, 1); };
  board.update(status(1, 0, 1), 1);  // joint 1: gains first
  board.update(status(2, 1, 0), 2);  // joint 2: reference first
  EXPECT_EQ(board.missing(ready), (std::vector<int>{1, 2}));
  board.update(status(1, 1, 1), 1);
  board.update(status(2, 1, 1), 2);
  EXPECT_TRUE(board.all(ready));
  // A status on another joint's topic counts for nobody.
  dds::StatusBoard other(2);
  EXPECT_FALSE(other.update(status(1, 1, 1), 2));
  EXPECT_FALSE(other.all(ready));
  dds::StatusSample stopping = status(1, 1, 1);
  EXPECT_FALSE(agent_stopped(stopping));
  stopping.health = dds::AgentHealth::kStopping;
  EXPECT_TRUE(agent_stopped(stopping));
}

TEST(ReferenceSample, CarriesEveryFieldOfTheSpec) {
  agents::ReferenceSpec spec;
  spec.kind = agents::ReferenceKind::kCosine;
  spec.amplitude_rad = -0.1;
  spec.frequency_hz = 1.5;
  spec.offset_rad = 0.1;
  spec.period_s = 1e-3;
  spec.start_tick = 2000;
  const dds::ReferenceSample s = reference_sample(spec, 3, 7);
  EXPECT_EQ(s.joint_id, 3);
  EXPECT_EQ(s.version, 7u);
  EXPECT_EQ(s.kind, dds::ReferenceKind::kCosine);
  EXPECT_EQ(s.amplitude_rad, -0.1);
  EXPECT_EQ(s.frequency_hz, 1.5);
  EXPECT_EQ(s.offset_rad, 0.1);
  EXPECT_EQ(s.period_s, 1e-3);
  EXPECT_EQ(s.start_tick, 2000u);
  for (auto [k, d] : {std::pair{agents::ReferenceKind::kHold, dds::ReferenceKind::kHold},
                      {agents::ReferenceKind::kStep, dds::ReferenceKind::kStep},
                      {agents::ReferenceKind::kSine, dds::ReferenceKind::kSine}}) {
    spec.kind = k;
    EXPECT_EQ(reference_sample(spec, 1, 1).kind, d);
  }
}

TEST(PickDomain, TheRequestThenTheEnvironmentThenAwayFromZero) {
  unsetenv("JOINTNET_DOMAIN");
  EXPECT_EQ(pick_domain(42), 42);
  const int picked = pick_domain(std::nullopt);
  EXPECT_EQ(picked, 100 + static_cast<int>(::getpid() % 100));
  setenv("JOINTNET_DOMAIN", "17", 1);
  EXPECT_EQ(pick_domain(std::nullopt), 17);
  EXPECT_EQ(pick_domain(42), 42);
  setenv("JOINTNET_DOMAIN", "seventeen", 1);
  EXPECT_THROW(pick_domain(std::nullopt), ConfigError);
  unsetenv("JOINTNET_DOMAIN");
  EXPECT_THROW(pick_domain(500), ConfigError);
}

TEST(PlotScript, AMissingScriptIsAWarningNotAnError) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("jointnet_plot_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const PlotRun r = run_plot_script("no_such_plot.py", {dir.string()}, dir / "plot.log");
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.warning, HasSubstr("no_such_plot.py"));
  for (const char* f : {"b.png", "a.png", "c.txt"}) std::ofstream(dir / f) << "x";
  EXPECT_EQ(files_with_extension(dir, ".png"), (std::vector<std::string>{"a.png", "b.png"}));
  EXPECT_TRUE(files_with_extension(dir / "missing", ".png").empty());
  std::filesystem::remove_all(dir);
}

// A run's plotter starts with the run (issue 14: its imports overlap the run) and draws only once
// its start file exists; a trace with an empty cell (a column one phase lacks) still plots.
TEST(PendingPlot, DrawsOnlyWhenLetGoAndReadsEmptyCells) {
  if (::access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const auto dir = std::filesystem::temp_directory_path() /
                   ("jointnet_pending_plot_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto start = dir / "plot.start";
  {
    PendingPlot plot("plot_run.py", {dir.string()}, dir / "plot.log", start);
    // The outputs appear after the script started, as in a run.
    std::ofstream(dir / "summary.json")
        << R"({"experiment": "test", "mode": "lockstep", "sim_s": 0.4, "ticks": 400, )"
        << R"("joints": [{"joint": 1, "step": {"phase": "step_j1", "overshoot_pct": 1.0, )"
        << R"("settling_time_s": 0.2}}]})";
    {
      std::ofstream trace(dir / "trace.csv");
      trace << "phase,tick,t,r1,q1,th1,m_q1,m_th1,u1\n";
      for (int k = 0; k < 400; ++k)
        trace << "step_j1," << k << "," << k * 1e-3 << ",0.1," << 0.1 * (1 - std::exp(-k / 50.0))
              << ",0.1," << (k == 7 ? "" : "0.1") << ",0.1,0.5\n";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_FALSE(std::filesystem::exists(dir / "step_j1_j1.png")) << "drew before it was let go";
    const PlotRun r = plot.run();
    EXPECT_TRUE(r.ok) << r.warning;
    EXPECT_TRUE(std::filesystem::exists(dir / "step_j1_j1.png"));
  }
  EXPECT_FALSE(std::filesystem::exists(start));
  std::filesystem::remove_all(dir);
}

/// Whether a process whose command line contains `text` runs (a scan of /proc).
bool process_with_argument_runs(const std::string& text) {
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    std::ifstream in(e.path() / "cmdline");
    const std::string cmdline((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    if (cmdline.find(text) != std::string::npos) return true;
  }
  return false;
}

// A run that fails before its outputs exist stops its waiting plotter with it; a plotter whose
// script is missing says so when it is let go.
TEST(PendingPlot, ANeverLetGoPlotterIsStoppedWithTheRun) {
  if (::access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const auto dir = std::filesystem::temp_directory_path() /
                   ("jointnet_pending_plot_stop_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    PendingPlot plot("plot_run.py", {dir.string()}, dir / "plot.log", dir / "plot.start");
    bool started = false;
    for (int i = 0; i < 500 && !started; ++i) {
      started = process_with_argument_runs(dir.string());
      if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(started) << "the plotter never ran";
  }
  EXPECT_FALSE(process_with_argument_runs(dir.string())) << "the plotter outlived its run";
  PendingPlot missing("no_such_plot.py", {dir.string()}, dir / "plot.log", dir / "x");
  const PlotRun r = missing.run();
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.warning, HasSubstr("no_such_plot.py"));
  std::filesystem::remove_all(dir);
}

TEST(FormatFixed, DecimalsOrTheMissingMark) {
  EXPECT_EQ(format_fixed(3.14159, 2), "3.14");
  EXPECT_EQ(format_fixed(-0.5, 0), "-0");  // printf rounds half to even
  EXPECT_EQ(format_fixed(std::nan(""), 1), "-");
  EXPECT_EQ(format_fixed(1.0 / 0.0, 1, "—"), "—");
  EXPECT_EQ(format_fixed(nlohmann::json(0.0208), 2, 1e3), "20.80");
  EXPECT_EQ(format_fixed(nlohmann::json(), 2), "-");
  EXPECT_EQ(format_fixed(nlohmann::json("text"), 2, 1.0, "—"), "—");
  EXPECT_EQ(matrix_json(Eigen::MatrixXd::Identity(2, 2)).dump(), "[[1.0,0.0],[0.0,1.0]]");
}

}  // namespace
}  // namespace jointnet::deploy
