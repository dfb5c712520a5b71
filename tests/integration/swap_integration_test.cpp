// Live gain swaps (issue 5) with real processes over real DDS on loopback (own domain ids 200-209,
// each process in its own process group, /dev/shm cleaned):
//  - lockstep `jointnet run --swap-at`: every joint switches at the same, requested tick during a
//    step response, no tick has two versions; with bumpless transfer the voltage at the switch
//    equals the old law's (< 1 % of the jump without it, which is large);
//  - realtime, with the designer node, 4 agents and the plant: malformed, non-finite,
//    wrong-sized and destabilizing sets are refused with a clear message and the loop untouched;
//    a stopped (SIGSTOP) agent makes the swap abort and no joint switches; a later swap succeeds
//    at one tick on every joint; an agent killed and restarted after it comes back with the new
//    version.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "domain_cleanup.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/swap/checks.hpp"
#include "jointnet/designer/swap/client.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

const std::string kArm = std::string(JOINTNET_SOURCE_DIR) + "/models/compact_arm.yaml";

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The gain files every test uses, designed once per test process before any DDS participant
/// exists (a design forks CSDP).
struct Files {
  fs::path dir, paper, faster, unstable, nan_file, three_joints, malformed;
  std::vector<double> paper_k, faster_k;
};

const Files& files() {
  static const Files f = [] {
    Files x;
    x.dir = fs::path(::testing::TempDir()) / ("swap_files_" + std::to_string(::getpid()));
    fs::create_directories(x.dir);
    const auto robot = plant::RobotModel::load(kArm);
    const auto paper = designer::gain_set_for(robot, kArm, {});
    // A clearly different, stable set: a heavier integrator and cheaper voltage.
    const auto faster = designer::gain_set_for(robot, kArm, {"", "", "Q5=5,R=1"});
    x.paper_k = designer::flatten(paper);
    x.faster_k = designer::flatten(faster);
    x.paper = x.dir / "paper.yaml";
    x.faster = x.dir / "faster.yaml";
    designer::write_gains_yaml(x.paper, paper);
    designer::write_gains_yaml(x.faster, faster);
    auto bad = paper;
    for (auto& j : bad.joints) j.kpm = -j.kpm;  // positive motor-position feedback
    x.unstable = x.dir / "unstable.yaml";
    designer::write_gains_yaml(x.unstable, bad);
    std::string text = slurp(x.paper);
    x.nan_file = x.dir / "nan.yaml";
    {
      std::string t = text;
      const auto at = t.find("Kd: ");
      t.replace(at, t.find(',', at) - at, "Kd: .nan");
      std::ofstream(x.nan_file) << t;
    }
    x.three_joints = x.dir / "three.yaml";
    {
      std::string t = text;
      t.erase(t.find("  - {joint: 4"));
      std::ofstream(x.three_joints) << t;
    }
    x.malformed = x.dir / "malformed.yaml";
    std::ofstream(x.malformed) << "format: jointnet-gains-1\njoints: [ {joint: 1, Kp: \n";
    return x;
  }();
  return f;
}

std::vector<std::string> run_args(int domain, const fs::path& out, bool bumpless) {
  std::vector<std::string> a = {JOINTNET_EXE,   "run",
                                "--mode",       "lockstep",
                                "--experiment", "step",
                                "--duration",   "3",
                                "--gains",      files().paper.string(),
                                "--swap-at",    "2.2",
                                "--swap-gains", files().faster.string(),
                                "--domain",     std::to_string(domain),
                                "--out",        out.string(),
                                "--no-plots",   "--quiet"};
  if (!bumpless) a.emplace_back("--swap-no-bumpless");
  return a;
}

/// v(k) of the old law on joint i from the trace alone: measured state of row k and the integrator
/// rebuilt as the agent runs it: z(0) from the take-over at tick 0 (the agent's first command
/// equals the drive's voltage, u(0) = -(K x(0) + k5 z(0))), then
/// z(k) = z(0) + sum_{j<k} (r(j) - theta_measured(j)) (no saturation, f = 0).
double old_law_voltage(const deploy::Trace& t, int i, Eigen::Index k,
                       const std::vector<double>& K) {
  const int n = t.num_joints;
  const double* g = &K[static_cast<std::size_t>(5 * i)];
  const auto feedback = [&](Eigen::Index r) {
    return g[0] * t.x_measured(r, i) + g[1] * t.x_measured(r, n + i) +
           g[2] * t.x_measured(r, 2 * n + i) + g[3] * t.x_measured(r, 3 * n + i);
  };
  double z = -(t.u(0, i) + feedback(0)) / g[4];
  for (Eigen::Index j = 0; j < k; ++j) z += t.reference(j, i) - t.x_measured(j, 2 * n + i);
  return -(feedback(k) + g[4] * z);
}

class Swap : public ::testing::Test {
 protected:
  void SetUp() override {
    (void)files();
    dds::clean_shm();
  }
  void TearDown() override { dds::clean_shm(); }
  /// Ends after each test's processes: what the SIGKILLed agent 2 left (issue 12).
  const cli_test::DomainCleanup cleanup_{200, 201, 202, 203, 204, 205, 206, 207, 208, 209};
};

TEST_F(Swap, LockstepEveryJointSwitchesAtTheSameTickAndBumplessKeepsTheVoltageContinuous) {
  const fs::path base =
      fs::path(::testing::TempDir()) / ("swap_lockstep_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  constexpr Eigen::Index kTick = 2200;  // 0.2 s into the 10 degree step of every joint (at 2 s)
  std::map<bool, deploy::Trace> traces;
  for (const bool bumpless : {true, false}) {
    const fs::path out = base / (bumpless ? "bumpless" : "plain");
    deploy::ChildProcess run("run", run_args(bumpless ? 200 : 201, out, bumpless),
                             base / (std::string(bumpless ? "b" : "p") + ".log"),
                             base / (std::string(bumpless ? "b" : "p") + ".out"));
    const auto rc = run.wait_for(120s);
    ASSERT_TRUE(rc.has_value()) << "jointnet run did not finish";
    // Without bumpless transfer the kick saturates the voltage, so that run fails its
    // voltage-limit check (exit kChecksFailed) on purpose; it must still finish and write its
    // outputs.
    if (bumpless)
      ASSERT_EQ(*rc, 0) << run.log_tail(30);
    else
      ASSERT_TRUE(*rc == 0 || *rc == to_int(ExitCode::kChecksFailed)) << run.log_tail(30);
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    ASSERT_TRUE(summary.contains("swap"));
    EXPECT_EQ(summary["swap"]["activation_tick"].get<Eigen::Index>(), kTick);
    EXPECT_EQ(summary["swap"]["bumpless"].get<bool>(), bumpless);
    ASSERT_EQ(summary["swap"]["phases"].size(), 1u);
    EXPECT_EQ(summary["swap"]["phases"][0]["version"].get<int>(), 2);
    EXPECT_THAT(slurp(out / "report.md"), HasSubstr("Live gain swap"));
    const deploy::Trace t = deploy::read_trace_csv(out / "phases" / "1_step.trace.csv");
    ASSERT_EQ(t.rows, 3000u);
    // Every tick has one version on every joint: 1 before the activation tick, 2 from it on.
    for (std::size_t k = 0; k < t.rows; ++k) {
      const auto r = static_cast<Eigen::Index>(k);
      const std::int64_t want = r < kTick ? 1 : 2;
      for (int i = 0; i < t.num_joints; ++i)
        ASSERT_EQ(t.gains_version(r, i), want) << "tick " << k << " joint " << i + 1;
    }
    traces.emplace(bumpless, t);
  }
  const deploy::Trace& b = traces.at(true);
  const deploy::Trace& p = traces.at(false);
  const auto& old_k = files().paper_k;
  double max_bumpless = 0.0, max_plain = 0.0;
  for (int i = 0; i < 4; ++i) {
    // The rebuilt old law reproduces the agents' voltage before the switch (validates it).
    EXPECT_NEAR(old_law_voltage(b, i, kTick - 1, old_k), b.u(kTick - 1, i), 1e-9) << i;
    // Lockstep is deterministic: both runs are the same loop up to the switch.
    for (Eigen::Index k = 0; k <= kTick; ++k)
      ASSERT_TRUE(b.x_measured.row(k) == p.x_measured.row(k)) << "tick " << k;
    const double v_old = old_law_voltage(b, i, kTick, old_k);
    const double jump_b = std::abs(b.u(kTick, i) - v_old);
    const double jump_p = std::abs(p.u(kTick, i) - v_old);
    RecordProperty("jump_bumpless_j" + std::to_string(i + 1), std::to_string(jump_b));
    RecordProperty("jump_plain_j" + std::to_string(i + 1), std::to_string(jump_p));
    std::printf("joint %d: voltage jump at the switch %.3g V bumpless, %.3g V without\n", i + 1,
                jump_b, jump_p);
    max_bumpless = std::max(max_bumpless, jump_b);
    max_plain = std::max(max_plain, jump_p);
    EXPECT_LT(jump_b, 0.01 * jump_p) << "joint " << i + 1;
  }
  EXPECT_GT(max_plain, 1.0) << "the jump without bumpless transfer should be large (V)";
  EXPECT_LT(max_bumpless, 1e-9);
}

/// The test's own participant: watches every agent's status and sends raw swap requests.
struct Watcher {
  explicit Watcher(int domain) : participant(options(domain)), status(participant, 4, &wake) {}
  static dds::ParticipantOptions options(int domain) {
    dds::ParticipantOptions o;
    o.name = "jointnet-swap-test";
    o.domain = domain;
    return o;
  }
  /// Waits until the latest status of every joint satisfies pred.
  template <class Pred>
  bool wait_all(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto seen = wake.generation();
      drain();
      bool ok = latest.size() == 4;
      for (const auto& [j, s] : latest) ok = ok && pred(s);
      if (ok) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      wake.wait_until(seen, deadline);
    }
  }
  void drain() {
    dds::Received<dds::StatusSample> s;
    std::uint16_t tj = 0;
    while (status.take(s, &tj))
      if (s.value.joint_id == tj) latest[tj] = s.value;
  }
  std::string describe() {
    drain();
    std::string out;
    for (const auto& [j, s] : latest)
      out += "joint " + std::to_string(j) + ": active v" + std::to_string(s.active_version) +
             " staged v" + std::to_string(s.staged_version) + " since " +
             std::to_string(s.active_since_tick) + " last tick " + std::to_string(s.last_tick) +
             " '" + s.message + "'\n";
    return out;
  }
  dds::Notifier wake;
  dds::Participant participant;
  dds::JointReaders<dds::StatusTopic> status;
  std::map<std::uint16_t, dds::StatusSample> latest;
};

struct SwapRun {
  int code = -1;
  std::string out, err;
};

SwapRun swap(int domain, const std::vector<std::string>& extra, const fs::path& dir,
             const std::string& tag) {
  std::vector<std::string> a = {JOINTNET_EXE, "swap", "--domain", std::to_string(domain),
                                "--quiet"};
  a.insert(a.end(), extra.begin(), extra.end());
  deploy::ChildProcess p("swap", a, dir / (tag + ".err"), dir / (tag + ".out"));
  const auto rc = p.wait_for(60s);
  SwapRun r;
  r.code = rc.value_or(-1);
  r.out = slurp(dir / (tag + ".out"));
  r.err = slurp(dir / (tag + ".err"));
  return r;
}

std::uint64_t field(const std::string& out, const std::string& key) {
  const auto at = out.find(" " + key + "=");
  if (at == std::string::npos) return 0;
  return std::stoull(out.substr(at + key.size() + 2));
}

TEST_F(Swap, RealtimeRefusalsAbortRetryAndRestartKeepEveryJointOnOneVersion) {
  constexpr int kDomain = 203;
  const fs::path dir = fs::path(::testing::TempDir()) / ("swap_rt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string dom = std::to_string(kDomain);
  const auto agent_args = [&](int j) {
    return std::vector<std::string>{
        JOINTNET_AGENT_EXE,   "--joint", std::to_string(j), "--domain", dom,
        "--status-period-ms", "50"};
  };
  std::vector<std::unique_ptr<deploy::ChildProcess>> agents;
  for (int j = 1; j <= 4; ++j)
    agents.push_back(std::make_unique<deploy::ChildProcess>(
        "agent" + std::to_string(j), agent_args(j), dir / ("agent" + std::to_string(j) + ".log")));
  deploy::ChildProcess designer(
      "designer",
      {JOINTNET_DESIGNER_EXE, "--robot", kArm, "--gains", files().paper.string(), "--domain", dom},
      dir / "designer.log");
  Watcher w(kDomain);
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.active_version == 1; }, 30s))
      << w.describe() << designer.log_tail();
  const fs::path trace = dir / "trace.csv";
  deploy::ChildProcess plant(
      "plant",
      {JOINTNET_PLANT_EXE, "--robot", kArm, "--mode", "realtime", "--duration", "30", "--domain",
       dom, "--trace", trace.string(), "--quiet"},
      dir / "plant.log");
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.last_tick > 200; }, 30s))
      << w.describe() << plant.log_tail();

  // 1. Refusals: nothing reaches an agent, the loop runs on with v1.
  SwapRun r = swap(kDomain, {"--gains", files().unstable.string()}, dir, "unstable");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("unstable: spectral radius"));
  r = swap(kDomain, {"--gains", files().nan_file.string()}, dir, "nan");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(files().nan_file.string()));
  EXPECT_THAT(r.err, HasSubstr("Kd"));
  r = swap(kDomain, {"--gains", files().three_joints.string()}, dir, "three");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("4"));
  r = swap(kDomain, {"--gains", files().malformed.string()}, dir, "malformed");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(files().malformed.string()));
  r = swap(kDomain, {"--gains", files().faster.string(), "--bounds", "1,150,2000,10,5"}, dir,
           "bounds");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("exceeds the bound |Kp| <= 1"));
  // A redesign (--set): a bad value is an error naming it, and the design's local check refuses a
  // set beyond the bounds before anything is sent.
  r = swap(kDomain, {"--set", "Q5=abc"}, dir, "set_bad");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("abc"));
  EXPECT_THAT(r.err, HasSubstr("Q5"));
  r = swap(kDomain, {"--set", "Q5=2", "--bounds", "1,150,2000,10,5"}, dir, "set_bounds");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("exceeds the bound |Kp| <= 1"));
  // The designer node checks on its own too (a client that skips the checks): raw requests.
  {
    dds::SwapRequestSample req;
    req.request_id = designer::new_swap_request_id();
    req.num_joints = 4;
    req.k = files().faster_k;
    req.k[7] = std::nan("");
    auto reply = designer::request_swap(w.participant, req, 10s, 10s);
    EXPECT_EQ(reply.outcome, dds::SwapOutcome::kRefused);
    EXPECT_THAT(reply.message, HasSubstr("joint 2 Kpm = nan is not finite"));
    req.request_id = designer::new_swap_request_id();
    req.k = std::vector<double>(files().faster_k.begin(), files().faster_k.end() - 1);
    reply = designer::request_swap(w.participant, req, 10s, 10s);
    EXPECT_EQ(reply.outcome, dds::SwapOutcome::kRefused);
    EXPECT_THAT(reply.message, HasSubstr("expected exactly 20"));
    req.request_id = designer::new_swap_request_id();
    req.k = files().paper_k;
    for (int i = 0; i < 4; ++i) req.k[static_cast<std::size_t>(5 * i + 2)] *= -1.0;
    reply = designer::request_swap(w.participant, req, 10s, 10s);
    EXPECT_EQ(reply.outcome, dds::SwapOutcome::kRefused);
    EXPECT_THAT(reply.message, HasSubstr("spectral radius"));
  }
  EXPECT_TRUE(w.wait_all(
      [](const dds::StatusSample& s) {
        return s.active_version == 1 && s.staged_version == 0 && s.gains_rejected == 0;
      },
      2s))
      << w.describe();

  // 2. A stopped agent cannot stage: the swap aborts, no joint switches.
  // The stop lasts 2 s, twice the participant lease: the others drop agent 4, which on waking
  // must re-create its participant to be matched again (agents/README.md, "A frozen agent").
  const auto stopped_at = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(agents[3]->pid(), SIGSTOP), 0);
  r = swap(kDomain, {"--gains", files().faster.string(), "--stage-timeout-ms", "300"}, dir,
           "abort");
  std::this_thread::sleep_until(stopped_at + 2s);
  ::kill(agents[3]->pid(), SIGCONT);
  EXPECT_EQ(r.code, 3) << r.err << r.out;
  EXPECT_THAT(r.err, HasSubstr("joint(s) 4 did not report staged v2"));
  EXPECT_THAT(r.err, HasSubstr("no joint switched"));
  // Agent 4 is back only when it answers the loop again: its last status before the SIGSTOP
  // satisfies the predicate too. On a loaded machine the stop outlasts the 1 s participant lease,
  // the others drop agent 4 and rediscover it after it resumes (an announcement period plus the
  // endpoint exchange, about a second when Fast DDS misses the first exchange).
  w.drain();
  std::uint64_t loop_tick = 0;
  for (const auto& [j, s] : w.latest)
    if (j != 4) loop_tick = std::max(loop_tick, s.last_tick);
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 1 && s.staged_version == 0 &&
               (s.joint_id != 4 || s.last_tick > loop_tick + 100);
      },
      10s))
      << w.describe() << agents[3]->log_tail();
  EXPECT_TRUE(agents[3]->wait_for_log("re-creating its DDS participant", 1s))
      << agents[3]->log_tail();

  // 3. A later swap succeeds: one activation tick for every joint. A 200-tick lead: with the
  // default 20 ticks, a commit delayed over 20 ms on a loaded machine makes it (rightly) late.
  // The stage timeout leaves the designer time to have rediscovered agent 4 too (the watcher's
  // fresh status from it does not prove the designer's match).
  r = swap(
      kDomain,
      {"--gains", files().faster.string(), "--lead-ticks", "200", "--stage-timeout-ms", "5000"},
      dir, "commit");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const std::uint64_t tick = field(r.out, "activation_tick");
  EXPECT_EQ(field(r.out, "version"), 3u) << r.out;  // v2 was burnt by the abort
  ASSERT_GT(tick, 0u);
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 3 && s.active_since_tick == tick;
      },
      3s))
      << w.describe();

  // 4. An agent killed and restarted after the swap comes back with v3, never v1 or v2.
  const std::uint64_t kill_tick = w.latest[2].last_tick;
  ::kill(-agents[1]->pid(), SIGKILL);
  agents[1]->wait_for(5s);
  agents[1] = std::make_unique<deploy::ChildProcess>("agent2b", agent_args(2), dir / "agent2b.log");
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 3 && (s.joint_id != 2 || s.last_tick > kill_tick + 50);
      },
      20s))
      << w.describe() << agents[1]->log_tail();
  EXPECT_THAT(slurp(dir / "agent2b.log"), ::testing::Not(HasSubstr("accepted gains v1")));

  // 5. A redesign with --set commits: v4, designed by the client, saved too.
  r = swap(kDomain,
           {"--set", "Q5=2", "--gains-out", (dir / "q5.yaml").string(), "--lead-ticks", "200",
            "--stage-timeout-ms", "5000"},
           dir, "set_commit");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_EQ(field(r.out, "version"), 4u) << r.out;
  const std::uint64_t tick4 = field(r.out, "activation_tick");
  ASSERT_GT(tick4, tick);
  EXPECT_TRUE(fs::exists(dir / "q5.yaml"));
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 4 && s.active_since_tick == tick4;
      },
      3s))
      << w.describe();

  // The plant runs until stopped (a fixed duration raced the steps above on a loaded machine);
  // SIGTERM ends its run cleanly, with the trace written.
  plant.signal(SIGTERM);
  const auto prc = plant.wait_for(30s);
  ASSERT_TRUE(prc.has_value()) << plant.log_tail();
  EXPECT_EQ(*prc, 130) << plant.log_tail();  // stopped by a signal, trace and summary written
  const deploy::Trace t = deploy::read_trace_csv(trace);
  // Per tick: the versions of the joints that answered are all equal; v2 never ran; v3 and v4
  // started on every joint exactly at their activation ticks.
  std::size_t rows_v1 = 0, rows_v3 = 0;
  for (std::size_t k = 0; k < t.rows; ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    std::int64_t v = 0;
    for (int i = 0; i < 4; ++i) {
      const std::int64_t g = t.gains_version(row, i);
      if (g == 0) continue;  // no command recorded for this tick (missed or agent restarting)
      ASSERT_NE(g, 2) << "tick " << k;
      ASSERT_EQ(g, k < tick ? 1 : k < tick4 ? 3 : 4) << "tick " << k << " joint " << i + 1;
      if (v != 0) {
        ASSERT_EQ(g, v) << "two versions at tick " << k;
      }
      v = g;
    }
    rows_v1 += v == 1;
    rows_v3 += v == 3;
  }
  EXPECT_GT(rows_v1, 100u);
  EXPECT_GT(rows_v3, 100u);
  designer.stop();
  for (auto& a : agents) a->stop();
}

}  // namespace
}  // namespace jointnet
