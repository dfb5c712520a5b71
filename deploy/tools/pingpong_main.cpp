// jointnet-pingpong: the DDS floor. A ping participant publishes JointState-typed samples, a pong
// participant (another process) answers each with a JointCommand-typed sample; the ping side
// reports the round-trip time percentiles. Same types, same XML profiles (state_*/command_*),
// same paths as the loop, so it is the floor of the control loop: the ping side waits in its own
// thread for the answer (listener -> queue -> thread, as the plant), the pong side answers in the
// DDS thread that delivers the ping (a dds::ReaderHook, as the agent; `--answer-in thread`: the
// listener -> queue -> thread hand-off the agent had before issue 14).
// --qos-variant picks the loop variant of the state/command profiles (jointnet_qos.xml) exactly
// as the nodes do; --rt-priority/--cpus/--mlockall apply the nodes' real-time hygiene to both
// sides, so `jointnet bench latency` measures its floor under the same conditions as the loop.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "jointnet/dds/participant.hpp"
#include "jointnet/deploy/analysis/metrics.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/log.hpp"
#include "jointnet/node/options.hpp"
#include "jointnet/node/shutdown.hpp"

extern char** environ;

namespace {

using namespace jointnet::dds;

// Own topic names so that a ping-pong never talks to a running system on the same domain.
struct PingTopic : StateTopic {
  static constexpr const char* kName = "jointnet_pingpong_ping";
};
struct PongTopic : CommandTopic {
  static constexpr const char* kName = "jointnet_pingpong_pong";
};

struct Options {
  std::string role = "both";
  jointnet::node::NodeOptions node;  // domain, QoS file, profile, variant, real-time settings
  int count = 10000;
  int warmup = 500;
  int timeout_ms = 10000;
  std::string json;
  std::string answer_in = "listener";  ///< pong: listener (as the agent) or thread
};

/// The pong for ping `s`.
CommandSample pong_for(const Received<StateSample>& s) {
  CommandSample c;
  c.joint_id = s.value.joint_id;
  c.tick = s.value.tick;
  c.state_publish_ns = s.value.publish_ns;
  c.receive_ns = s.receive_ns;
  c.publish_ns = monotonic_ns();
  return c;
}

/// --answer-in listener: the pong written in the thread that delivers the ping.
class AnswerInListener final : public ReaderHook<StateSample> {
 public:
  explicit AnswerInListener(Writer<PongTopic>& out) : out_(out) {}
  Delivery on_sample(Received<StateSample>& s) noexcept override {
    out_.write(pong_for(s));
    return Delivery::kConsumed;
  }

 private:
  Writer<PongTopic>& out_;
};

ParticipantOptions participant_options(const Options& o, const char* name) {
  return o.node.participant(name);
}

int run_pong(const Options& o, Notifier& wake, const jointnet::node::ShutdownSignal& shutdown) {
  Participant participant(participant_options(o, "jointnet-pong"));
  Writer<PongTopic> out(participant);
  AnswerInListener answer(out);  // outlives the reader
  Reader<PingTopic> in(participant, &wake);
  if (o.answer_in == "listener") in.set_hook(&answer);
  Received<StateSample> s;
  while (!shutdown.requested()) {
    const std::uint64_t seen = wake.generation();
    if (!in.take(s)) {
      wake.wait_until(seen, std::chrono::steady_clock::now() + std::chrono::seconds(1));
      continue;
    }
    out.write(pong_for(s));
  }
  in.set_hook(nullptr);
  return 0;
}

/// Prints the round trips' percentiles (and writes them as JSON with --json).
/// `lost`: measured round trips without an answer within 1 s; `warmup_lost`: warm-up ones (over
/// UDP one was lost now and then; the likely cause, not verified: the first ping answered before
/// the pong's writer has matched the ping's reader, and a volatile answer to a reader its writer
/// does not know yet is never sent).
void report(const Options& o, const Participant& participant, std::vector<double> rtt_us, int lost,
            int warmup_lost, double wall_s) {
  std::sort(rtt_us.begin(), rtt_us.end());
  // The one percentile definition of jointnet (jointnet/deploy/analysis/metrics.hpp).
  const jointnet::deploy::Percentiles pc = jointnet::deploy::percentiles(rtt_us);
  const bool none = rtt_us.empty();
  const double p50 = none ? NAN : pc.p50, p90 = none ? NAN : pc.p90, p99 = none ? NAN : pc.p99,
               p999 = none ? NAN : pc.p999, max = none ? NAN : pc.max,
               min = none ? NAN : rtt_us.front();
  // Serialized sizes of the two messages (the bytes on the wire per hop, as in the loop).
  PingTopic::PubSub ping_type;
  PongTopic::PubSub pong_type;
  const unsigned ping_bytes = ping_type.m_typeSize, pong_bytes = pong_type.m_typeSize;
  const std::string variant =
      participant.qos_variant().empty() ? "reliable" : participant.qos_variant();
  std::printf(
      "jointnet-pingpong: profile %s, variant %s, pong answers in its %s, %zu round trips (%d "
      "lost; %d of the warm-up), payload JointState %u B / JointCommand %u B\n"
      "  rtt_us min %.1f p50 %.1f p90 %.1f p99 %.1f p99.9 %.1f max %.1f (wall %.2f s)\n",
      participant.profile().c_str(), variant.c_str(), o.answer_in.c_str(), rtt_us.size(), lost,
      warmup_lost, ping_bytes, pong_bytes, min, p50, p90, p99, p999, max, wall_s);
  if (o.json.empty()) return;
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  const nlohmann::json j{{"profile", participant.profile()},
                         {"qos_variant", variant},
                         {"answer_in", o.answer_in},
                         {"round_trips", rtt_us.size()},
                         {"lost", lost},
                         {"warmup_lost", warmup_lost},
                         {"ping_bytes", ping_bytes},
                         {"pong_bytes", pong_bytes},
                         {"rtt_us",
                          {{"min", num(min)},
                           {"p50", num(p50)},
                           {"p90", num(p90)},
                           {"p99", num(p99)},
                           {"p999", num(p999)},
                           {"max", num(max)}}},
                         {"wall_s", wall_s}};
  std::ofstream f(o.json);
  f << j.dump(2) << "\n";
  if (!f) throw jointnet::ConfigError("could not write " + o.json);
}

int run_ping(const Options& o, Notifier& wake, const jointnet::node::ShutdownSignal& shutdown) {
  Participant participant(participant_options(o, "jointnet-ping"));
  Writer<PingTopic> out(participant);
  Reader<PongTopic> in(participant, &wake);
  const auto match_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (!out.wait_for_matched(1, match_timeout) || !in.wait_for_matched(1, match_timeout)) {
    std::cerr << "jointnet-pingpong: no pong matched within " << o.timeout_ms << " ms\n";
    return jointnet::to_int(jointnet::ExitCode::kNotDiscovered);
  }
  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(o.count));
  int lost = 0, warmup_lost = 0;
  Received<CommandSample> c;
  const std::int64_t start_ns = monotonic_ns();
  for (int i = 0; i < o.warmup + o.count && !shutdown.requested(); ++i) {
    StateSample s;
    s.joint_id = 1;
    s.tick = static_cast<std::uint64_t>(i);
    s.publish_ns = monotonic_ns();
    out.write(s);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    bool got = false;
    while (!got && std::chrono::steady_clock::now() < deadline) {
      const std::uint64_t seen = wake.generation();
      while (in.take(c)) {
        if (c.value.tick == s.tick) got = true;  // older answers (after a loss) are skipped
      }
      if (!got) wake.wait_until(seen, deadline);
    }
    const std::int64_t now = monotonic_ns();
    if (!got) {
      ++(i >= o.warmup ? lost : warmup_lost);
      continue;
    }
    if (i >= o.warmup) rtt_us.push_back(static_cast<double>(now - s.publish_ns) * 1e-3);
  }
  const double wall_s = static_cast<double>(monotonic_ns() - start_ns) * 1e-9;
  report(o, participant, rtt_us, lost, warmup_lost, wall_s);
  return jointnet::to_int(rtt_us.empty() ? jointnet::ExitCode::kNotDiscovered
                                         : jointnet::ExitCode::kOk);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jointnet-pingpong: DDS round-trip floor with the JointState/JointCommand types"};
  Options o;
  app.add_option("--role", o.role, "ping, pong, or both (pong in a child process)")
      ->check(CLI::IsMember({"ping", "pong", "both"}));
  jointnet::node::add_node_options(app, o.node);
  app.add_option("--count", o.count, "measured round trips")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "unmeasured round trips first")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--timeout-ms", o.timeout_ms, "discovery timeout (ms)")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", o.json, "also write the result as JSON to this file");
  app.add_option("--answer-in", o.answer_in,
                 "where the pong side answers: listener (in the DDS thread that delivers the "
                 "ping, as the agent computes its command) or thread (queued for its own thread)")
      ->check(CLI::IsMember({"listener", "thread"}))
      ->capture_default_str();
  if (const auto rc = jointnet::node::parse_command_line(app, argc, argv)) return *rc;
  return jointnet::node::run_main("jointnet-pingpong", [&] {
    // Before any DDS thread exists (threads inherit policy and affinity); reported either way.
    if (const auto rt = jointnet::node::apply_realtime(o.node.realtime); !rt.items.empty())
      jointnet::node::Logger("jointnet-pingpong " + o.role).info("%s", rt.describe().c_str());
    Notifier wake;
    jointnet::node::ShutdownSignal shutdown(wake);
    if (o.role == "pong") return run_pong(o, wake, shutdown);
    if (o.role == "ping") return run_ping(o, wake, shutdown);
    // both: the pong side in a child process (in-process delivery would bypass the transport).
    std::vector<std::string> args = {argv[0], "--role", "pong", "--answer-in", o.answer_in};
    for (const auto& a : o.node.to_args()) args.push_back(a);
    std::vector<char*> cargv;
    for (auto& a : args) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
    pid_t child = 0;
    if (posix_spawn(&child, "/proc/self/exe", nullptr, &attr, cargv.data(), environ) != 0)
      throw jointnet::Error(jointnet::ExitCode::kError, "could not start the pong process");
    posix_spawnattr_destroy(&attr);
    int rc = jointnet::to_int(jointnet::ExitCode::kError);
    try {
      rc = run_ping(o, wake, shutdown);
    } catch (...) {
      kill(child, SIGTERM);
      waitpid(child, nullptr, 0);
      throw;
    }
    kill(child, SIGTERM);
    int status = 0;
    waitpid(child, &status, 0);
    return rc;
  });
}
