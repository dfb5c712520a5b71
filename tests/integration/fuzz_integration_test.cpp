// Bad data on the wire (issue 12, domain 35): while a realtime `jointnet run` runs, a participant
// without any role publishes malformed and hostile samples on every topic the nodes read (states,
// commands, gains, commits, references, agent statuses, swap requests). Every one must be refused
// and counted on the status topics and in the summaries, no process may die, and the run must
// pass its checks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "cli_test_support.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/topics.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/launcher/process.hpp"

namespace {

namespace fs = std::filesystem;
namespace dds = jointnet::dds;
namespace cli_test = jointnet::cli_test;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 35;
constexpr int kJoints = 4;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint64_t kFar = 1'000'000'000;  // ticks ahead: 11 days at 1 kHz

/// What the fuzzer sent, per kind (joint kinds summed over the joints).
struct Sent {
  std::map<std::string, std::uint64_t> n;
  void count(const std::string& kind) { ++n[kind]; }
  std::uint64_t operator[](const std::string& kind) const {
    const auto it = n.find(kind);
    return it == n.end() ? 0 : it->second;
  }
};

/// The hostile participant: its writers on every topic and the readers it watches the run with.
class Fuzzer {
 public:
  Fuzzer()
      : participant_({"jointnet-fuzzer", kDomain}),
        states_(participant_, kJoints),
        commands_(participant_, kJoints),
        gains_(participant_, kJoints),
        references_(participant_, kJoints),
        statuses_(participant_, kJoints),
        commits_(participant_),
        requests_(participant_),
        watch_status_(participant_, kJoints),
        watch_designer_(participant_) {}

  /// Runs until `stop`: waits for the loop, then one hostile round every 20 ms while the loop
  /// runs (the agents' statuses show new ticks; it stops 300 ms after the last new tick, so that
  /// the agents' last statuses are theirs). The loop's tick comes from the agents' statuses
  /// (10 Hz), not from a state reader of its own: one more state reader would add to the plant's
  /// work every tick.
  void run(const std::atomic<bool>& stop) {
    std::uint64_t round = 0;
    while (!stop) {
      watch();
      const bool flowing = loop_ticks_ > 200 && Clock::now() - last_state_ < 300ms;
      if (flowing) {
        fuzz_loop(round);
        if (round % 5 == 0) fuzz_slow(round / 5);
        if (round % 10 == 0) fuzz_requests(round / 10);
        ++round;
      }
      std::this_thread::sleep_for(20ms);
    }
  }

  Sent sent;
  std::uint64_t rounds() const { return sent["rounds"]; }
  /// The agents' state deadline misses in their last real statuses, summed.
  std::uint64_t state_deadline_misses() const {
    std::uint64_t n = 0;
    for (const auto& [joint, st] : real_status_) n += st.state_deadline_misses;
    return n;
  }
  /// The last DesignerStatus seen and whether there was one.
  dds::DesignerStatusSample designer;
  bool designer_seen = false;
  std::uint64_t loop_ticks_ = 0;  // the newest real tick seen

 private:
  /// Takes what the run publishes: the agents' real statuses (the loop's tick and plant session
  /// from them), the designer's.
  void watch() {
    dds::Received<dds::StatusSample> st;
    std::uint16_t topic = 0;
    while (watch_status_.take(st, &topic)) {
      const auto& v = st.value;
      if (v.joint_id != topic || v.last_tick >= kFar / 2) continue;  // one of ours
      real_status_[topic] = v;
      real_session_ = v.plant_session_id;
      if (v.last_tick > loop_ticks_) {
        loop_ticks_ = v.last_tick;
        last_state_ = Clock::now();
      }
    }
    dds::Received<dds::DesignerStatusSample> d;
    while (watch_designer_.take(d)) {
      designer = d.value;
      designer_seen = true;
    }
  }

  /// States and commands of every joint: one hostile kind per joint and round, in turn.
  void fuzz_loop(std::uint64_t round) {
    sent.count("rounds");
    const std::uint64_t k = loop_ticks_;
    for (std::uint16_t j = 1; j <= kJoints; ++j) {
      dds::StateSample x;
      x.joint_id = j;
      x.tick = k;
      x.session_id = real_session_;
      x.sim_time_s = static_cast<double>(k) * 1e-3;
      dds::CommandSample c;
      c.joint_id = j;
      c.tick = k;
      c.u = 1.0;
      c.gains_version = 1;
      switch ((round + j) % 6) {
        case 0:
          x.q = kNaN;
          c.u = kNaN;
          sent.count("state.malformed");
          sent.count("command.bad_value");
          break;
        case 1:
          x.thetad = -kInf;
          c.u = 1e300;
          sent.count("state.malformed");
          sent.count("command.bad_value");
          break;
        case 2:
          x.theta = 1e6;
          c.u = -kInf;
          sent.count("state.malformed");
          sent.count("command.bad_value");
          break;
        case 3:  // far ahead
          x.tick = k + kFar;
          c.tick = k + kFar;
          sent.count("state.far_tick");
          sent.count("command.future");
          break;
        case 4:  // another joint's id on this joint's topic
          x.joint_id = static_cast<std::uint16_t>(j % kJoints + 1);
          x.tick = k + 1;
          c.joint_id = 9;
          sent.count("state.foreign");
          sent.count("command.foreign");
          break;
        case 5:  // a forged plant session (state), a command far behind
          x.session_id = real_session_ + 0xBAD;
          x.tick = 0;
          c.tick = k > 500 ? k - 500 : 0;
          sent.count("state.session");
          sent.count("command.stale");
          break;
      }
      states_.at(j).write(x);
      commands_.at(j).write(c);
    }
  }

  /// Gains, references, commits and forged statuses: one hostile kind per joint and round.
  void fuzz_slow(std::uint64_t round) {
    for (std::uint16_t j = 1; j <= kJoints; ++j) {
      dds::GainsSample g;
      g.joint_id = j;
      g.version = 50 + static_cast<std::uint32_t>(round);
      g.k = {-8.0, 5.0, 100.0, 0.5, -0.5};
      const bool replay = (round + j) % 6 == 5;
      switch ((round + j) % 6) {
        case 0:
          g.k.resize(3);  // wrong length
          break;
        case 1:
          g.k[1] = kNaN;
          break;
        case 2:
          g.k[2] = 1e300;
          break;
        case 3:
          g.voltage_limit_v = 1e6;
          break;
        case 4:
          g.version = 0;
          break;
        case 5:  // a replay of the designer's version 1 in the stage role: stale
          g.version = 1;
          g.mode = dds::GainsMode::kStage;
          break;
      }
      sent.count(replay ? "gains.stale" : "gains.malformed");
      gains_.at(j).write(g);

      dds::ReferenceSample r;
      r.joint_id = j;
      r.version = 100 + static_cast<std::uint32_t>(round);
      r.kind = dds::ReferenceKind::kStep;
      r.amplitude_rad = 0.5;
      switch (round % 3) {
        case 0:
          r.amplitude_rad = kNaN;
          break;
        case 1:
          r.period_s = 0.0;
          break;
        case 2:
          r.version = 0;
          break;
      }
      sent.count("reference");
      references_.at(j).write(r);

      // A forged status: another joint's id on this topic, or the agent's own last status with
      // a last tick far ahead of the loop (for the designer's tick estimate).
      if (round % 2 == 0) {
        dds::StatusSample s;
        s.joint_id = 9;
        s.last_tick = kFar;
        statuses_.at(j).write(s);
        sent.count("status");
      } else if (const auto it = real_status_.find(j); it != real_status_.end()) {
        dds::StatusSample s = it->second;
        s.last_tick += kFar;
        s.publish_ns = dds::monotonic_ns();
        statuses_.at(j).write(s);
        sent.count("status");
      }
    }
    // Commits and aborts of versions nobody staged.
    commits_.write({static_cast<std::uint32_t>(7000 + round), 0, (round % 2) != 0});
    sent.count("commit");
  }

  /// Malformed swap requests, each id once and then replayed.
  void fuzz_requests(std::uint64_t round) {
    dds::SwapRequestSample q;
    q.request_id = 900000 + static_cast<std::uint32_t>(round);
    q.num_joints = kJoints;
    q.k.assign(5 * kJoints, 1.0);
    switch (round % 4) {
      case 0:
        q.num_joints = 9;
        break;
      case 1:
        q.k.resize(7);
        break;
      case 2:
        q.k[3] = kNaN;
        break;
      case 3:
        q.bounds = {1.0, 2.0, 3.0};
        break;
    }
    requests_.write(q);
    requests_.write(q);  // the replay
    sent.count("request");
    sent.count("request.replay");
  }

  dds::Participant participant_;
  dds::JointWriters<dds::StateTopic> states_;
  dds::JointWriters<dds::CommandTopic> commands_;
  dds::JointWriters<dds::GainsTopic> gains_;
  dds::JointWriters<dds::ReferenceTopic> references_;
  dds::JointWriters<dds::StatusTopic> statuses_;
  dds::Writer<dds::GainsCommitTopic> commits_;
  dds::Writer<dds::SwapRequestTopic> requests_;
  dds::JointReaders<dds::StatusTopic> watch_status_;
  dds::Reader<dds::DesignerStatusTopic> watch_designer_;
  std::map<std::uint16_t, dds::StatusSample> real_status_;
  std::uint64_t real_session_ = 0;
  Clock::time_point last_state_{};
};

std::uint64_t summed(const nlohmann::json& summary, const char* key) {
  std::uint64_t n = 0;
  for (const auto& j : summary["joints"]) n += j["refused"].value(key, std::uint64_t{0});
  return n;
}

/// `got` hostile samples of a kind were counted out of `sent`: at least one, at most all, and
/// (DDS keeps the last few samples per instance, so a burst may overwrite one before it is
/// taken) most of them.
void expect_counted(const char* what, std::uint64_t got, std::uint64_t sent) {
  SCOPED_TRACE(what);
  EXPECT_GT(sent, 0u);
  EXPECT_LE(got, sent);
  EXPECT_GE(2 * got, sent) << got << " of " << sent << " counted";
}

// The fuzzer's swap requests have no reply reader: the designer used to wait 500 ms for one per
// request (every 200 ms a new one), so it spent the run blocked, took few statuses and requests
// and sometimes had to be SIGKILLed at stop. Its replies now wait off its thread (the flood test
// below). The rate is that of a misbehaving peer on a real network, not a flood: per 20 ms one
// sample on each joint's state and command topics (400 samples/s), per 100 ms gains, references,
// statuses and a commit, per 200 ms two swap requests; the fuzzer's process took 2.4-4 % of one
// core (session 6, measured), so it takes no core from the loop.
// Disabled in session 5 for failed control checks; session 6 measured two causes:
// - The run was 3 s: a 2 s hold and a 1 s step, judged `settled` on its last 0.1 s, while joint
//   2 settles in 0.90 s: a coin flip with or without the fuzzer (4 of 9 runs without it failed,
//   and one under SCHED_FIFO with 10 missed commands). Now 4 s: a 2 s step, joint 2 settled 1 s
//   before its last 0.2 s are judged.
// - The product: a forged joint id on a joint's topic is a DDS instance of its own, which Fast DDS
//   reported as missing its 5 ms deadline for the rest of the run: ~200 a second per reader, ~2300
//   per 3 s run over the 4 agents' state readers and as many over the plant's command readers,
//   each a wake-up and a status (the designer woke 739 times a second instead of 106). dds::Reader
//   now counts only the own joint's instance (21-460 misses per run left, all real, from the
//   machine's load); loop p50 under the fuzzer, median of 5 interleaved runs at load 2.9-5.5: 1031
//   us before, 375 us after, 490 us without the fuzzer (bench/RESULTS.md).
// The loop runs without real-time priority (as every integration test): at load 3-9 it missed
// 1-74 % of its 16000 commands' samples and passed its checks (10 of 10 consecutive runs at load
// 2.7-3.9, 5 of 5 at 5.3-8.9).
TEST(Fuzz, HostileSamplesOnEveryTopicAreRefusedAndCountedAndTheRunPassesItsChecks) {
  const fs::path out = cli_test::fresh_dir("jointnet_fuzz_it", "run");
  std::atomic<bool> stop{false};
  Fuzzer fuzzer;
  std::thread hostile([&] { fuzzer.run(stop); });
  const auto r = cli_test::run_command(
      std::string(JOINTNET_EXE) +
      " run --mode realtime --experiment step --duration 4 --no-plots --domain 35 --out " +
      out.string());
  stop = true;
  hostile.join();
  const Sent& sent = fuzzer.sent;
  for (const auto& [kind, n] : sent.n) std::cout << "sent " << kind << ": " << n << "\n";

  // No process died and the loop passed its checks (stable, settled, under the voltage limit,
  // only the designer's gains versions).
  EXPECT_EQ(r.exit_code, 0) << r.output;  // (the counters below are checked either way)
  EXPECT_EQ(cli_test::count_nodes(kDomain), 0);
  // Every node stopped on its own when the launcher asked (none had to be killed).
  EXPECT_EQ(r.output.find("ended with status"), std::string::npos) << r.output;
  ASSERT_GT(fuzzer.rounds(), 100u) << "the fuzzer barely ran: " << r.output;
  const auto s = cli_test::read_json(out / "summary.json");
  EXPECT_TRUE(s["checks"]["passed"].get<bool>()) << s["checks"].dump();
  EXPECT_TRUE(s["checks"]["only_designer_versions"].get<bool>());

  // The agents refused and counted every kind (summary.json, from their last AgentStatus).
  std::cout << "refused: ";
  for (const auto& j : s["joints"]) std::cout << j["refused"].dump() << " ";
  std::cout << "\n";
  expect_counted("malformed states", summed(s, "malformed_states"), sent["state.malformed"]);
  expect_counted("far-ahead states", summed(s, "far_tick_states"), sent["state.far_tick"]);
  // A forged session is refused as such while the plant is heard; after an agent heard nothing
  // for 20 ms (a loaded machine) it is dropped as stale instead (tick 0).
  expect_counted(
      "forged sessions",
      std::min(summed(s, "session_states") + summed(s, "stale_states"), sent["state.session"]),
      sent["state.session"]);
  EXPECT_GE(summed(s, "foreign_samples"), sent["state.foreign"] / 2);
  expect_counted("malformed gains", summed(s, "gains"), sent["gains.malformed"]);
  expect_counted("replayed gains", summed(s, "stale_gains"), sent["gains.stale"]);
  expect_counted("references", summed(s, "references"), sent["reference"]);
  // The commit topic is shared: every agent sees every commit.
  expect_counted("commits", summed(s, "commits_ignored"), kJoints * sent["commit"]);
  EXPECT_EQ(summed(s, "tick_resyncs"), 0u);  // the real states never stopped being answered

  // The plant refused the commands (its JSON summary of the phase).
  const auto plant = cli_test::read_json(out / "phases" / "1_step.plant.json");
  std::uint64_t command_misses = 0;
  for (const auto& j : plant["drives"]["per_joint"])
    command_misses += j["command_deadline_misses"].get<std::uint64_t>();
  std::cout << "loop latency (us): p50 " << s["latency_us"]["p50"] << ", p99 "
            << s["latency_us"]["p99"] << "; missed commands " << plant.value("missed_commands", 0)
            << "; deadline misses: commands " << command_misses << ", states "
            << fuzzer.state_deadline_misses() << "; drive events "
            << plant["drives"]["events"].size() << "\n";
  std::cout << "plant: bad_value " << plant.value("bad_value_commands", 0) << ", foreign "
            << plant.value("foreign_commands", 0) << ", stale " << plant.value("stale_commands", 0)
            << "\n";
  expect_counted("bad-value commands", plant["bad_value_commands"].get<std::uint64_t>(),
                 sent["command.bad_value"]);
  EXPECT_GE(plant["foreign_commands"].get<std::uint64_t>(), sent["command.foreign"] / 2);
  EXPECT_GE(plant["stale_commands"].get<std::uint64_t>(),
            (sent["command.future"] + sent["command.stale"]) / 2);

  // The designer refused and counted the forged statuses and the malformed or replayed requests.
  ASSERT_TRUE(fuzzer.designer_seen);
  std::cout << "designer: statuses_refused " << fuzzer.designer.statuses_refused
            << ", requests_refused " << fuzzer.designer.requests_refused << ", duplicates "
            << fuzzer.designer.duplicate_requests << "\n";
  EXPECT_GT(fuzzer.designer.statuses_refused, 0u);
  EXPECT_LE(fuzzer.designer.statuses_refused, sent["status"]);
  EXPECT_GT(fuzzer.designer.requests_refused, 0u);
  EXPECT_LE(fuzzer.designer.requests_refused, sent["request"]);
  EXPECT_GT(fuzzer.designer.duplicate_requests, 0u);
  EXPECT_LE(fuzzer.designer.duplicate_requests, sent["request.replay"]);
  EXPECT_EQ(fuzzer.designer.active_version, 1u);

  // The trace: every command computed with the designer's version 1 (0: a missed tick).
  const jointnet::deploy::Trace t =
      jointnet::deploy::read_trace_csv(out / "phases" / "1_step.trace.csv");
  ASSERT_GT(t.rows, 2000u);
  EXPECT_EQ(t.gains_version.maxCoeff(), 1);
  EXPECT_GE(t.gains_version.minCoeff(), 0);
  fs::remove_all(out);
}

// A flood of swap requests from a participant without a reply reader (domain 36; the DoS of
// NOTES.md session 4): the designer refuses and counts each at once (a reply waits for a reader
// in a bounded queue, not on the coordinator's thread, which used to block 500 ms per request),
// a client with a reply reader still gets its reply, and SIGTERM stops the node promptly.
TEST(Fuzz, AFloodOfSwapRequestsWithoutAReplyReaderDoesNotStallTheDesigner) {
  constexpr int kFloodDomain = 36;
  constexpr std::uint32_t kFlood = 40;
  const fs::path dir = cli_test::fresh_dir("jointnet_fuzz_it", "flood");
  fs::create_directories(dir);
  jointnet::deploy::ChildProcess designer(
      "designer",
      {JOINTNET_DESIGNER_EXE, "--robot",
       std::string(JOINTNET_SOURCE_DIR) + "/models/compact_arm.yaml", "--domain",
       std::to_string(kFloodDomain), "--listen-ms", "0"},
      dir / "designer.log");
  dds::Participant p({"jointnet-fuzzer", kFloodDomain});
  dds::Writer<dds::SwapRequestTopic> requests(p);
  dds::Reader<dds::DesignerStatusTopic> status(p);
  dds::DesignerStatusSample last;
  const auto refused_so_far = [&] {
    dds::Received<dds::DesignerStatusSample> d;
    while (status.take(d)) last = d.value;
    return last.requests_refused;
  };
  ASSERT_TRUE(requests.wait_for_matched(1, 60s)) << designer.log_tail();
  ASSERT_TRUE(designer.wait_for_log("swap requests on", 60s)) << designer.log_tail();
  dds::SwapRequestSample q;
  q.num_joints = 9;  // refused: the running system has 4
  q.k.assign(5 * kJoints, 1.0);
  // A first request, re-sent until counted: the designer's reader has matched this writer (a
  // Fast DDS reader drops samples of a writer it has not matched yet; the topic keeps only 8).
  q.request_id = 909999;
  ASSERT_TRUE(cli_test::wait_until(
      [&] {
        requests.write(q);
        return refused_so_far() >= 1;
      },
      30s, 200ms))
      << designer.log_tail();
  const auto t0 = Clock::now();
  for (std::uint32_t i = 0; i < kFlood; ++i) {  // paced: the topic keeps the last 8 samples
    q.request_id = 910000 + i;
    ASSERT_TRUE(requests.write(q));
    std::this_thread::sleep_for(10ms);
  }
  // 40 × 500 ms = 20 s before; now the time to take and refuse them.
  const bool all = cli_test::wait_until([&] { return refused_so_far() >= kFlood + 1; }, 5s);
  const double s_taken = std::chrono::duration<double>(Clock::now() - t0).count();
  std::cout << "designer refused " << last.requests_refused - 1 << " of " << kFlood
            << " requests without a reply reader in " << s_taken << " s\n";
  EXPECT_TRUE(all) << designer.log_tail();
  EXPECT_EQ(last.requests_refused, kFlood + 1);
  EXPECT_THAT(designer.log(), ::testing::HasSubstr("no swap reply reader matched"));

  // A client with a reply reader gets its answer; the outcome's word is not repeated.
  dds::Reader<dds::SwapReplyTopic> replies(p);
  ASSERT_TRUE(replies.wait_for_matched(1, 30s)) << designer.log_tail();
  q.request_id = 920000;
  ASSERT_TRUE(requests.write(q));
  dds::Received<dds::SwapReplySample> reply;
  const bool answered = cli_test::wait_until(
      [&] {
        while (replies.take(reply))
          if (reply.value.request_id == q.request_id) return true;
        return false;
      },
      5s);
  ASSERT_TRUE(answered) << designer.log_tail();
  EXPECT_EQ(reply.value.outcome, dds::SwapOutcome::kRefused);
  EXPECT_THAT(reply.value.message, ::testing::StartsWith("the request is for 9 joints"));
  EXPECT_TRUE(designer.wait_for_log("swap request 920000: refused: the request is for 9", 5s))
      << designer.log_tail();
  EXPECT_EQ(designer.log().find("refused: refused"), std::string::npos) << designer.log_tail();

  const auto stop0 = Clock::now();
  EXPECT_EQ(designer.stop(3000ms), 0) << designer.log_tail();
  EXPECT_LT(Clock::now() - stop0, 2s);
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
