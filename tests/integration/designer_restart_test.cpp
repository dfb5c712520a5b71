// A designer restarted over a running, swapped system (issue 12), with real processes over real
// DDS on loopback (DDS domain 62, each process in its own process group, /dev/shm cleaned):
//  - the loop runs on while the designer is down (SIGKILL): every agent keeps answering with the
//    swapped set v2;
//  - the restarted designer (given the paper set as its starting set) recovers the running set
//    and version from the agents instead of republishing its own: DesignerStatus says recovered,
//    active v2; no agent switches or stages anything;
//  - its next swap is checked against the set that really runs (the reply carries the transition
//    check computed from the swapped set, not from its starting set) and numbered v3;
//  - a stopped (SIGSTOP) agent does not stall its coordinator: while a swap waits for it to
//    stage, another request is answered busy within a second; the swap aborts, v3 is burnt.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "domain_cleanup.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/swap/checks.hpp"
#include "jointnet/designer/swap/client.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 62;
constexpr int kFrozenDomain = 65;  ///< the frozen designer's test
const std::string kArm = std::string(JOINTNET_SOURCE_DIR) + "/models/compact_arm.yaml";

/// The paper's set and a clearly different stable one, designed before any participant exists
/// (a design forks CSDP).
struct Sets {
  fs::path dir, paper_file;
  std::vector<double> paper, faster;
  std::string paper_after_faster, paper_after_paper;  ///< check_swap's messages
};

const Sets& sets() {
  static const Sets s = [] {
    Sets x;
    x.dir = fs::path(::testing::TempDir()) / ("designer_restart_" + std::to_string(::getpid()));
    fs::remove_all(x.dir);
    fs::create_directories(x.dir);
    const auto robot = plant::RobotModel::load(kArm);
    const auto paper = designer::gain_set_for(robot, kArm, {});
    x.paper = designer::flatten(paper);
    x.faster = designer::flatten(designer::gain_set_for(robot, kArm, {"", "", "Q5=5,R=1"}));
    x.paper_file = x.dir / "paper.yaml";
    designer::write_gains_yaml(x.paper_file, paper);
    const auto model = designer::augmented_model_for(
        robot, designer::load_design_weights(kArm, robot.num_joints()));
    x.paper_after_faster = designer::check_swap(model, x.paper, x.faster, {}, false).message;
    x.paper_after_paper = designer::check_swap(model, x.paper, x.paper, {}, false).message;
    return x;
  }();
  return s;
}

/// The test's participant: every agent's status, the designer's status, swap requests.
struct Watcher {
  explicit Watcher(int domain = kDomain)
      : participant(options(domain)),
        status(participant, 4, &wake),
        designer(participant, &wake),
        client(participant) {}
  static dds::ParticipantOptions options(int domain) {
    dds::ParticipantOptions o;
    o.name = "jointnet-designer-restart-test";
    o.domain = domain;
    return o;
  }
  void drain() {
    dds::Received<dds::StatusSample> s;
    std::uint16_t tj = 0;
    while (status.take(s, &tj))
      if (s.value.joint_id == tj) {
        latest[tj] = s.value;
        if (check) check(s.value);
      }
    dds::Received<dds::DesignerStatusSample> d;
    while (designer.take(d)) designer_latest.push_back(d.value);
  }
  /// Waits until `done` holds (drained first); false after `timeout`.
  template <class Done>
  bool wait(Done done, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto seen = wake.generation();
      drain();
      if (done()) return true;
      if (Clock::now() >= deadline) return false;
      wake.wait_until(seen, deadline);
    }
  }
  template <class Pred>
  bool wait_all(Pred pred, std::chrono::milliseconds timeout) {
    return wait(
        [&] {
          bool ok = latest.size() == 4;
          for (const auto& [j, s] : latest) ok = ok && pred(s);
          return ok;
        },
        timeout);
  }
  std::string describe() {
    drain();
    std::string out;
    for (const auto& [j, s] : latest)
      out += "joint " + std::to_string(j) + ": active v" + std::to_string(s.active_version) +
             " staged v" + std::to_string(s.staged_version) + " since " +
             std::to_string(s.active_since_tick) + " tick " + std::to_string(s.last_tick) + " '" +
             s.message + "'\n";
    return out;
  }
  dds::SwapReplySample swap(const std::vector<double>& k, std::uint32_t stage_timeout_ms = 0) {
    dds::SwapRequestSample req;
    req.request_id = designer::new_swap_request_id();
    req.num_joints = 4;
    req.k = k;
    req.lead_ticks = 300;  // the activation tick is not what this test is about: keep it easy
    req.stage_timeout_ms = stage_timeout_ms;
    return client.request(req, 20s, 20s);
  }
  dds::Notifier wake;
  dds::Participant participant;
  dds::JointReaders<dds::StatusTopic> status;
  dds::Reader<dds::DesignerStatusTopic> designer;
  designer::SwapClient client;
  std::map<std::uint16_t, dds::StatusSample> latest;
  std::vector<dds::DesignerStatusSample> designer_latest;
  std::function<void(const dds::StatusSample&)> check;  ///< runs on every status taken
};

class DesignerRestart : public ::testing::Test {
 protected:
  void SetUp() override {
    (void)sets();
    dds::clean_shm();
  }
  void TearDown() override {
    failed_ = failed_ || HasFailure();
    dds::clean_shm();
  }
  /// The sets' folder (every test's gains file and logs) goes once the last test passed; else
  /// it is kept: the nodes' logs.
  static void TearDownTestSuite() {
    if (!failed_) fs::remove_all(sets().dir);
  }
  static inline bool failed_ = false;
  /// Ends after the test's processes: what the SIGKILLed designer left (issue 12).
  const cli_test::DomainCleanup cleanup_{kDomain, kFrozenDomain};
};

std::vector<std::string> designer_args(int domain = kDomain) {
  return {JOINTNET_DESIGNER_EXE, "--robot", kArm, "--gains", sets().paper_file.string(), "--domain",
          std::to_string(domain)};
}

/// Agents 1..4 on `domain`, each logging to `<log_stem><j>.log`.
std::vector<std::unique_ptr<deploy::ChildProcess>> start_agents(const std::string& domain,
                                                                const fs::path& log_stem) {
  std::vector<std::unique_ptr<deploy::ChildProcess>> agents;
  for (int j = 1; j <= 4; ++j)
    agents.push_back(std::make_unique<deploy::ChildProcess>(
        "agent" + std::to_string(j),
        std::vector<std::string>{JOINTNET_AGENT_EXE, "--joint", std::to_string(j), "--domain",
                                 domain, "--status-period-ms", "50"},
        log_stem.string() + std::to_string(j) + ".log"));
  return agents;
}

TEST_F(DesignerRestart, RecoversTheRunningSetChecksTheNextSwapAgainstItAndNeverStalls) {
  const fs::path& dir = sets().dir;
  const std::string dom = std::to_string(kDomain);
  std::vector<std::unique_ptr<deploy::ChildProcess>> agents = start_agents(dom, dir / "agent");
  auto first =
      std::make_unique<deploy::ChildProcess>("designer", designer_args(), dir / "designer1.log");
  Watcher w;
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.active_version == 1; }, 30s))
      << w.describe() << first->log_tail();
  deploy::ChildProcess plant("plant",
                             {JOINTNET_PLANT_EXE, "--robot", kArm, "--mode", "realtime",
                              "--duration", "60", "--domain", dom, "--quiet"},
                             dir / "plant.log");
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.last_tick > 200; }, 30s))
      << w.describe() << plant.log_tail();

  // The first designer swaps to the faster set: v2.
  dds::SwapReplySample r = w.swap(sets().faster);
  ASSERT_EQ(r.outcome, dds::SwapOutcome::kCommitted) << r.message << first->log_tail();
  ASSERT_EQ(r.version, 2u);
  const std::uint64_t t2 = r.activation_tick;
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 2 && s.active_since_tick == t2;
      },
      5s))
      << w.describe();

  // Killed: the loop runs on with v2, nothing switches.
  first->signal(SIGKILL);
  ASSERT_TRUE(first->wait_for(5s).has_value());
  std::map<std::uint16_t, std::uint64_t> at_kill;
  for (const auto& [j, s] : w.latest) at_kill[j] = s.last_tick;
  bool switched = false;
  w.check = [&](const dds::StatusSample& s) {
    switched =
        switched || s.active_version != 2 || s.active_since_tick != t2 || s.staged_version != 0;
  };
  EXPECT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) { return s.last_tick > at_kill[s.joint_id] + 500; }, 10s))
      << "the loop stalled without the designer\n"
      << w.describe();

  // Restarted with the paper set as its starting set: it adopts v2 from the agents.
  w.designer_latest.clear();
  deploy::ChildProcess second("designer", designer_args(), dir / "designer2.log");
  ASSERT_TRUE(w.wait(
      [&] {
        return std::any_of(w.designer_latest.begin(), w.designer_latest.end(),
                           [](const dds::DesignerStatusSample& d) { return d.recovered; });
      },
      20s))
      << second.log_tail();
  const auto recovered =
      *std::find_if(w.designer_latest.begin(), w.designer_latest.end(),
                    [](const dds::DesignerStatusSample& d) { return d.recovered; });
  EXPECT_EQ(recovered.active_version, 2u);
  EXPECT_THAT(second.log(), HasSubstr("recovered the running set from the agents"));
  // A while later, still no agent switched or staged anything.
  std::map<std::uint16_t, std::uint64_t> at_recovery;
  for (const auto& [j, s] : w.latest) at_recovery[j] = s.last_tick;
  EXPECT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) { return s.last_tick > at_recovery[s.joint_id] + 300; }, 10s))
      << w.describe();
  EXPECT_FALSE(switched) << "an agent left v2 after the designer restart\n" << w.describe();
  w.check = nullptr;

  // A stopped agent does not stall the coordinator: while a swap waits for it to stage, another
  // request is answered busy at once. Stopped for well under a second: a longer stop makes Fast
  // DDS 2.9.1 declare the agent's shared-memory port dead and replace it, and the agent then
  // never hears anything again.
  designer::SwapClient probe(w.participant);
  dds::SwapReplySample aborted;
  ASSERT_EQ(::kill(agents[3]->pid(), SIGSTOP), 0);
  std::thread first_swap([&] { aborted = w.swap(sets().paper, 400); });
  const bool staged = second.wait_for_log("staged v3 on every joint", 5s);
  dds::SwapRequestSample req;
  req.request_id = designer::new_swap_request_id();
  req.num_joints = 4;
  req.k = sets().paper;
  const auto t0 = Clock::now();
  const dds::SwapReplySample busy = probe.request(req, 5s, 5s);
  const auto probe_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
  first_swap.join();
  ::kill(agents[3]->pid(), SIGCONT);
  EXPECT_TRUE(staged) << second.log_tail();
  EXPECT_EQ(busy.outcome, dds::SwapOutcome::kBusy) << busy.message;
  EXPECT_LT(probe_ms, 1000) << "a request waited behind the stopped agent";
  EXPECT_EQ(aborted.outcome, dds::SwapOutcome::kAborted) << aborted.message;
  EXPECT_THAT(aborted.message, HasSubstr("joint(s) 4 did not report staged v3"));
  ASSERT_TRUE(w.wait_all(
      [](const dds::StatusSample& s) { return s.active_version == 2 && s.staged_version == 0; },
      10s))
      << w.describe();

  // The next swap is checked against the set that runs (v2, faster) and numbered above it
  // (v3 was burnt by the abort: v4).
  ASSERT_NE(sets().paper_after_faster, sets().paper_after_paper);
  r = w.swap(sets().paper);
  ASSERT_EQ(r.outcome, dds::SwapOutcome::kCommitted) << r.message << second.log_tail();
  EXPECT_EQ(r.version, 4u);
  EXPECT_THAT(r.message, HasSubstr(sets().paper_after_faster));
  ASSERT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 4 && s.active_since_tick == r.activation_tick;
      },
      5s))
      << w.describe();
  plant.stop();
  second.stop();
  for (auto& a : agents) a->stop();
}

// A designer stopped (SIGSTOP) for 2 s, twice its participant lease, in a realtime run (domain
// 65): the agents and clients drop it, and Fast DDS 2.9 would never match it again. On waking it
// re-creates its participant (as the agent and the plant do) and writes its TRANSIENT_LOCAL gains
// again: a reader that joins afterwards gets joint 1's gains v1 from it, and the next swap
// request is answered, committed and run by every agent.
TEST_F(DesignerRestart, AFrozenDesignerReCreatesItsParticipantAndTheNextSwapRuns) {
  const fs::path& dir = sets().dir;
  const std::string dom = std::to_string(kFrozenDomain);
  std::vector<std::unique_ptr<deploy::ChildProcess>> agents =
      start_agents(dom, dir / "frozen_agent");
  deploy::ChildProcess designer("designer", designer_args(kFrozenDomain),
                                dir / "frozen_designer.log");
  Watcher w(kFrozenDomain);
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.active_version == 1; }, 30s))
      << w.describe() << designer.log_tail();
  deploy::ChildProcess plant("plant",
                             {JOINTNET_PLANT_EXE, "--robot", kArm, "--mode", "realtime",
                              "--duration", "60", "--domain", dom, "--quiet"},
                             dir / "frozen_plant.log");
  ASSERT_TRUE(w.wait_all([](const dds::StatusSample& s) { return s.last_tick > 200; }, 30s))
      << w.describe() << plant.log_tail();

  ASSERT_EQ(::kill(designer.pid(), SIGSTOP), 0);
  std::this_thread::sleep_for(2s);  // the freeze itself (2 leases), not a wait for an event
  ASSERT_EQ(::kill(designer.pid(), SIGCONT), 0);
  ASSERT_TRUE(designer.wait_for_log("DDS participant re-created", 10s)) << designer.log_tail();
  EXPECT_THAT(designer.log(), HasSubstr("wrote the last gains of 4 joint(s) again"));

  // Joins after the rebuild: only the new participant can give it the TRANSIENT_LOCAL gains.
  dds::Reader<dds::GainsTopic> late(w.participant, dds::JointTopic{1});
  dds::Received<dds::GainsSample> g;
  ASSERT_TRUE(late.take_wait(g, 10s)) << "no gains from the re-created designer\n"
                                      << designer.log_tail();
  EXPECT_EQ(g.value.joint_id, 1);
  EXPECT_EQ(g.value.version, 1u);

  // The next swap reaches it, is committed and runs on every joint.
  const dds::SwapReplySample r = w.swap(sets().faster);
  ASSERT_EQ(r.outcome, dds::SwapOutcome::kCommitted) << r.message << designer.log_tail();
  EXPECT_EQ(r.version, 2u);
  EXPECT_TRUE(w.wait_all(
      [&](const dds::StatusSample& s) {
        return s.active_version == 2 && s.active_since_tick == r.activation_tick;
      },
      5s))
      << w.describe();
  EXPECT_FALSE(plant.poll()) << "the plant ended: " << plant.log_tail();
  plant.stop();
  designer.stop();
  for (auto& a : agents) a->stop();
}

}  // namespace
}  // namespace jointnet
