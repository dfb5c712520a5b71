// Integration tests of jointnet-agent over real DDS on loopback: real agent processes (each in its
// own process group), a test participant that plays plant + designer through jointnet::dds, own
// domain ids per test, waits with deadlines, SIGTERM shutdown checked, /dev/shm cleaned.
#include <unistd.h>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "jointnet/agents/joint_controller.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/launcher/process.hpp"

namespace jointnet {
namespace {

using namespace std::chrono_literals;
using dds::Received;

constexpr std::array<std::array<double, 5>, 2> kTable{
    {{-8.24, 5.72, 103.57, 0.58, -0.5}, {-196.08, 11.45, 277.07, 1.43, -0.34}}};

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// One jointnet-agent process in its own process group, stderr to a log file.
class AgentProcess : public deploy::ChildProcess {
 public:
  AgentProcess(int joint, int domain, const std::vector<std::string>& extra = {})
      : ChildProcess("agent " + std::to_string(joint), command(joint, domain, extra),
                     ::testing::TempDir() + "/jointnet_agent_" + std::to_string(domain) + "_" +
                         std::to_string(joint) + ".log") {}
  bool started() const { return pid() > 0; }

 private:
  static std::vector<std::string> command(int joint, int domain,
                                          const std::vector<std::string>& extra) {
    std::vector<std::string> args = {
        JOINTNET_AGENT_EXE,   "--joint", std::to_string(joint), "--domain", std::to_string(domain),
        "--status-period-ms", "50"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
};

/// The test's own participant: plant + designer + status monitor, on the per-joint topics of
/// joints 1 and 2 (jointnet/j<i>/...).
struct Harness {
  explicit Harness(int domain)
      : participant({"jointnet-test-harness", domain, "", dds::kDefaultParticipantProfile}),
        states(participant, 2),
        gains(participant, 2),
        references(participant, 2),
        commands(participant, 2, &wake),
        status(participant, 2, &wake) {}
  ~Harness() = default;

  /// Waits for a status of `joint` that satisfies `pred`.
  template <class Pred>
  bool wait_status(std::uint16_t joint, Pred pred, std::chrono::milliseconds timeout,
                   dds::StatusSample* out = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    Received<dds::StatusSample> s;
    while (std::chrono::steady_clock::now() < deadline) {
      const auto seen = wake.generation();
      while (status.take(s)) {
        ++statuses_seen;
        last_status[s.value.joint_id] = s.value;
        if (s.value.joint_id == joint && pred(s.value)) {
          if (out) *out = s.value;
          return true;
        }
      }
      wake.wait_until(seen, deadline);
    }
    return false;
  }
  /// Waits for the command of (joint, tick); other commands are stored.
  bool wait_command(std::uint16_t joint, std::uint64_t tick, dds::CommandSample& out,
                    std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    Received<dds::CommandSample> c;
    for (;;) {
      if (auto it = got.find({joint, tick}); it != got.end()) {
        out = it->second;
        return true;
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      const auto seen = wake.generation();
      while (commands.take(c)) got[{c.value.joint_id, c.value.tick}] = c.value;
      if (got.count({joint, tick}) == 0) wake.wait_until(seen, deadline);
    }
  }

  dds::Notifier wake;
  dds::Participant participant;
  dds::JointWriters<dds::StateTopic> states;
  dds::JointWriters<dds::GainsTopic> gains;
  dds::JointWriters<dds::ReferenceTopic> references;
  dds::JointReaders<dds::CommandTopic> commands;
  dds::JointReaders<dds::StatusTopic> status;
  std::map<std::pair<std::uint16_t, std::uint64_t>, dds::CommandSample> got;
  std::map<std::uint16_t, dds::StatusSample> last_status;
  int statuses_seen = 0;
};

dds::GainsSample gains_for(std::uint16_t joint, std::uint32_t version, double f = 0.25) {
  dds::GainsSample g;
  g.joint_id = joint;
  g.version = version;
  g.k.assign(kTable[joint - 1].begin(), kTable[joint - 1].end());
  g.feedforward = f;
  g.voltage_limit_v = 24.0;
  return g;
}

class AgentIntegration : public ::testing::Test {
 protected:
  void TearDown() override { dds::clean_shm(); }
};

// Two agents, lockstep over DDS, against the same JointController run in this process: every
// command is bit-identical, the timestamps are ordered, and the agents exit 0 on SIGTERM.
// Agent 1 computes in its DDS listener (the default), agent 2 in its node thread (--compute-in
// node, the path before issue 14): both must equal the in-process controller exactly.
TEST_F(AgentIntegration, LockstepCommandsEqualInProcessController) {
  constexpr int kDomain = 171;
  AgentProcess a1(1, kDomain), a2(2, kDomain, {"--compute-in", "node"});
  ASSERT_TRUE(a1.started() && a2.started());
  Harness h(kDomain);
  for (std::uint16_t j : {1, 2}) {
    ASSERT_TRUE(h.states.at(j).wait_for_matched(1, 20s)) << a1.log() << a2.log();
    ASSERT_TRUE(h.commands.at(j).wait_for_matched(1, 20s));
  }

  // Designer: gains and references (TRANSIENT_LOCAL, so they reach the agents whenever matched).
  ASSERT_TRUE(h.gains.write(gains_for(1, 1)));
  ASSERT_TRUE(h.gains.write(gains_for(2, 1)));
  dds::ReferenceSample r1{1, 1, dds::ReferenceKind::kStep, 0.1745, 0.0, 0.0, 0.001, 20};
  dds::ReferenceSample r2{2, 1, dds::ReferenceKind::kCosine, -0.1745, 1.0, 0.1745, 0.001, 10};
  ASSERT_TRUE(h.references.write(r1));
  ASSERT_TRUE(h.references.write(r2));
  for (std::uint16_t j : {1, 2})
    ASSERT_TRUE(h.wait_status(
        j, [](const dds::StatusSample& s) { return s.active_version == 1; }, 20s))
        << "joint " << j << (j == 1 ? a1.log() : a2.log());
  // The references come from another writer: wait until both are acknowledged by the agents.
  for (std::uint16_t j : {1, 2})
    ASSERT_TRUE(h.references.at(j).native().wait_for_acknowledgments(
                    eprosima::fastrtps::Duration_t(20, 0)) == ReturnCode_t::RETCODE_OK);
  for (std::uint16_t j : {1, 2})  // and each agent reports the version it runs (typed)
    ASSERT_TRUE(h.wait_status(
        j, [](const dds::StatusSample& s) { return s.reference_version == 1; }, 20s))
        << "joint " << j << (j == 1 ? a1.log() : a2.log());

  // The in-process twin.
  std::array<agents::JointController, 2> twin{agents::JointController(1),
                                              agents::JointController(2)};
  for (std::uint16_t j : {1, 2}) {
    const auto g = gains_for(j, 1);
    agents::GainsCheck c = agents::check_gains({j, 1, g.k, g.feedforward, 24.0, false}, j);
    ASSERT_TRUE(c.ok);
    twin[j - 1].activate(c.gains, 0, true);
    const auto& r = j == 1 ? r1 : r2;
    twin[j - 1].set_reference(
        {j == 1 ? agents::ReferenceKind::kStep : agents::ReferenceKind::kCosine, r.amplitude_rad,
         r.frequency_hz, r.offset_rad, r.period_s, r.start_tick, r.version});
  }

  std::mt19937 rng(1234);
  std::normal_distribution<double> noise(0.0, 0.02);
  constexpr std::uint64_t kTicks = 300;
  const std::int64_t loop_start_ns = dds::monotonic_ns();
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    std::array<dds::StateSample, 2> s;
    for (std::uint16_t j : {1, 2}) {
      auto& x = s[j - 1];
      x.joint_id = j;
      x.tick = k;
      x.sim_time_s = static_cast<double>(k) * 0.001;
      x.q = noise(rng);
      x.qd = noise(rng);
      x.theta = noise(rng);
      x.thetad = noise(rng);
      x.u_applied = 0.25 * j;  // what the drive applies: the agent takes over at it at tick 0
      x.publish_ns = dds::monotonic_ns();
      ASSERT_TRUE(h.states.write(x));
    }
    for (std::uint16_t j : {1, 2}) {
      dds::CommandSample c;
      ASSERT_TRUE(h.wait_command(j, k, c, 10s)) << "joint " << j << " tick " << k;
      const auto& x = s[j - 1];
      // The agent's take-over (intake.hpp): its first command with gains tracks u_applied.
      const agents::Command t =
          twin[j - 1].step({k, x.q, x.qd, x.theta, x.thetad},
                           k == 0 ? std::optional<double>(x.u_applied) : std::nullopt);
      if (k == 0) {
        ASSERT_NEAR(c.u, x.u_applied, 1e-12) << "joint " << j << ": no take-over";
      }
      ASSERT_EQ(c.u, t.u) << "joint " << j << " tick " << k;  // bit-identical
      ASSERT_EQ(c.reference, t.reference);
      ASSERT_EQ(c.integrator, t.integrator);
      ASSERT_EQ(c.gains_version, 1u);
      ASSERT_EQ(c.state_publish_ns, x.publish_ns);
      ASSERT_GE(c.receive_ns, x.publish_ns);
      ASSERT_GE(c.publish_ns, c.receive_ns);
    }
  }
  std::printf("lockstep over DDS, 2 agents: %.1f us per tick (mean of %d)\n",
              static_cast<double>(dds::monotonic_ns() - loop_start_ns) * 1e-3 / kTicks,
              static_cast<int>(kTicks));
  // Over 300 ticks the references were active (step from 20, cosine from 10).
  EXPECT_EQ((h.got[{1, kTicks - 1}].reference), 0.1745);
  EXPECT_EQ(a1.stop(), 0) << a1.log();
  EXPECT_EQ(a2.stop(), 0) << a2.log();
  EXPECT_NE(a1.log().find("stopping on signal 15"), std::string::npos) << a1.log();
}

// Foreign samples and bad gains, injected by the test on joint 1's own topics (the only place
// an agent of joint 1 can see them: it has no reader on any other joint's topic, see the next
// test). The old `--no-content-filter` flag is still accepted and changes nothing.
TEST_F(AgentIntegration, IgnoresOtherJointsAndRejectsBadGains) {
  constexpr int kDomain = 172;
  AgentProcess a1(1, kDomain, {"--no-content-filter"});
  ASSERT_TRUE(a1.started());
  Harness h(kDomain);
  ASSERT_TRUE(h.states.at(1).wait_for_matched(1, 20s)) << a1.log();
  ASSERT_TRUE(h.gains.at(1).wait_for_matched(1, 20s)) << a1.log();
  ASSERT_TRUE(h.status.at(1).wait_for_matched(1, 20s)) << a1.log();
  ASSERT_TRUE(h.gains.write(gains_for(1, 1)));
  ASSERT_TRUE(h.wait_status(
      1, [](const dds::StatusSample& s) { return s.active_version == 1; }, 20s))
      << a1.log() << " statuses seen: " << h.statuses_seen << " overflows " << h.status.overflows()
      << " gen " << h.wake.generation();

  // A state of joint 2 injected on joint 1's state topic: no command for joint 2, counted as
  // foreign. (JointWriters would route it to joint 2's topic: write through joint 1's writer.)
  dds::StateSample foreign;
  foreign.joint_id = 2;
  foreign.tick = 0;
  foreign.theta = 0.5;
  ASSERT_TRUE(h.states.at(1).write(foreign));
  ASSERT_TRUE(h.wait_status(
      1, [](const dds::StatusSample& s) { return s.foreign_samples_dropped >= 1; }, 10s));

  // Bad gains: wrong joint id, NaN, wrong length. Each rejected with its reason; v1 stays.
  dds::GainsSample wrong_joint = gains_for(1, 2);
  wrong_joint.joint_id = 2;
  dds::GainsSample nan = gains_for(1, 3);
  nan.k[1] = std::numeric_limits<double>::quiet_NaN();
  dds::GainsSample four = gains_for(1, 4);
  four.k.pop_back();
  struct Bad {
    dds::GainsSample g;
    std::string reason;
    dds::RejectReason code;
  };
  const Bad bad[] = {
      {wrong_joint, "joint id 2 is not this agent's joint 1", dds::RejectReason::kWrongJoint},
      {nan, "k[1] (Kd) = nan is not finite", dds::RejectReason::kNotFinite},
      {four, "got 4 gains, expected exactly 5", dds::RejectReason::kBadLength}};
  std::uint64_t rejected = 0;
  for (const auto& [g, reason, code] : bad) {
    ASSERT_TRUE(h.gains.at(1).write(g));  // on joint 1's gains topic, whatever its joint_id
    ++rejected;
    dds::StatusSample st;
    ASSERT_TRUE(h.wait_status(
        1, [&](const dds::StatusSample& s) { return s.gains_rejected >= rejected; }, 10s, &st))
        << reason << "\n"
        << a1.log();
    EXPECT_NE(st.message.find(reason), std::string::npos) << st.message;
    EXPECT_EQ(st.rejected_gains_version, g.version);  // the typed fields a designer reads
    EXPECT_EQ(st.gains_reject_reason, code) << dds::to_string(st.gains_reject_reason);
    EXPECT_EQ(st.health, dds::AgentHealth::kFault);
    EXPECT_EQ(st.active_version, 1u);
  }
  // Its own joint still runs on v1, and joint 2 never got a command.
  dds::StateSample mine;
  mine.joint_id = 1;
  mine.tick = 5;
  mine.theta = 0.01;
  ASSERT_TRUE(h.states.write(mine));
  dds::CommandSample c;
  ASSERT_TRUE(h.wait_command(1, 5, c, 10s));
  EXPECT_EQ(c.gains_version, 1u);
  EXPECT_EQ(h.got.count({2, 0}), 0u);
  EXPECT_EQ(a1.stop(), 0);
  const std::string log = a1.log();
  for (const auto& b : bad) EXPECT_NE(log.find(b.reason), std::string::npos) << log;
  EXPECT_NE(log.find("dropped a jointnet/j1/state sample of joint 2"), std::string::npos) << log;
}

// What the agent subscribes to, as seen by DDS discovery from another participant: exactly its
// own joint's state, gains and reference topics (no content filter), plus the (joint-less)
// commit topic; it writes only its own joint's command and status topics. No other joint's data
// can reach it: DDS delivers a topic's samples only to readers of that topic.
class DiscoveryRecorder : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      eprosima::fastdds::dds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard lock(mutex_);
    names_[info.info.m_guid.guidPrefix] = info.info.m_participantName.to_string();
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    std::lock_guard lock(mutex_);
    const auto& cf = info.info.content_filter();
    std::string filter;
    if (cf.filter_expression.size() > 0) {
      filter = cf.filter_expression;
      for (const auto& p : cf.expression_parameters) {
        filter += '|';  // appended piecewise: g++ 12 warns falsely (-Wrestrict) on "|" + ...
        filter += p.to_string();
      }
    }
    readers_[info.info.guid().guidPrefix].insert(info.info.topicName().to_string() + " " + filter);
    cv_.notify_all();
  }
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard lock(mutex_);
    writers_[info.info.guid().guidPrefix].insert(info.info.topicName().to_string());
    cv_.notify_all();
  }
  /// Readers and writers of the participant called `name`, once it has >= n readers, m writers.
  bool wait(const std::string& name, std::size_t n, std::size_t m, std::set<std::string>& readers,
            std::set<std::string>& writers, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] {
      for (const auto& [prefix, pname] : names_) {
        if (pname != name) continue;
        if (readers_[prefix].size() >= n && writers_[prefix].size() >= m) {
          readers = readers_[prefix];
          writers = writers_[prefix];
          return true;
        }
      }
      return false;
    });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> names_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::set<std::string>> readers_, writers_;
};

TEST_F(AgentIntegration, ReadersSubscribeOnlyToTheirOwnJoint) {
  constexpr int kDomain = 173;
  dds::Participant observer(
      {"jointnet-test-observer", kDomain, "", dds::kDefaultParticipantProfile});
  DiscoveryRecorder recorder;
  observer.native().set_listener(&recorder, eprosima::fastdds::dds::StatusMask::none());
  AgentProcess a3(3, kDomain);
  ASSERT_TRUE(a3.started());
  std::set<std::string> readers, writers;
  ASSERT_TRUE(recorder.wait("jointnet-agent-3", 4, 2, readers, writers, 20s)) << a3.log();
  EXPECT_EQ(readers, (std::set<std::string>{"jointnet/j3/state ", "jointnet/j3/gains ",
                                            "jointnet/j3/reference ", "jointnet_gains_commit "}));
  EXPECT_EQ(writers, (std::set<std::string>{"jointnet/j3/command", "jointnet/j3/status"}));
  EXPECT_EQ(a3.stop(), 0);
  observer.native().set_listener(nullptr);
}

// The agent binary links no plant, model or designer code.
TEST(AgentLinks, NoPlantModelOrDesignerDependencies) {
  const std::vector<std::string> forbidden = {"plant", "designer", "sundials", "cvode", "kdl",
                                              "urdf",  "sdp",      "lapack",   "yaml",  "eigen"};
  auto lower = [](std::string s) {
    for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return s;
  };
  // 1. The CMake link interface of jointnet-agent and of every jointnet library under it.
  const std::string link = read_file(JOINTNET_AGENT_LINK_FILE);
  ASSERT_NE(link.find("jointnet-agent:"), std::string::npos) << link;
  EXPECT_NE(link.find("jointnet::agents"), std::string::npos) << link;
  for (const auto& f : forbidden)
    EXPECT_EQ(lower(link).find(f), std::string::npos) << f << "\n" << link;
  // 2. The shared libraries the binary needs (readelf -d NEEDED).
  const std::string out = ::testing::TempDir() + "/jointnet_agent_needed.txt";
  ASSERT_EQ(std::system(("readelf -d " + std::string(JOINTNET_AGENT_EXE) + " > " + out).c_str()),
            0);
  const std::string needed = read_file(out);
  ASSERT_NE(needed.find("libfastrtps"), std::string::npos) << needed;
  for (const auto& f : forbidden)
    EXPECT_EQ(lower(needed).find(f), std::string::npos) << f << "\n" << needed;
  // 3. No symbol of those components was linked in statically.
  const std::string syms = ::testing::TempDir() + "/jointnet_agent_syms.txt";
  ASSERT_EQ(std::system(("nm -C " + std::string(JOINTNET_AGENT_EXE) + " > " + syms).c_str()), 0);
  const std::string nm = read_file(syms);
  ASSERT_NE(nm.find("jointnet::agents::JointController::step"), std::string::npos);
  for (const char* ns :
       {"jointnet::plant", "jointnet::designer", "KDL::", "urdf::", "Eigen::", "CVode", "YAML::"})
    EXPECT_EQ(nm.find(ns), std::string::npos) << ns;
}

// The ping-pong runs (its numbers are recorded by bench/, not asserted here).
TEST_F(AgentIntegration, PingPongReportsRoundTrips) {
  const std::string json = ::testing::TempDir() + "/jointnet_pingpong.json";
  const std::string cmd = std::string(JOINTNET_PINGPONG_EXE) +
                          " --role both --domain 174 --count 300 --warmup 50 --json " + json +
                          " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string j = read_file(json);
  EXPECT_NE(j.find("\"round_trips\": 300"), std::string::npos) << j;
  EXPECT_NE(j.find("\"lost\": 0"), std::string::npos) << j;  // of the 300 measured ones
  EXPECT_NE(j.find("\"warmup_lost\""), std::string::npos) << j;
}

}  // namespace
}  // namespace jointnet
