// jointnet-pingpong: the DDS floor. A ping participant publishes JointState-typed samples, a pong
// participant (another process) answers each with a JointCommand-typed sample; the ping side
// reports the round-trip time percentiles. Same types, same XML profiles (state_*/command_*),
// same listener -> queue -> thread hand-off as the agent, so it is the floor of the control loop.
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

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/realtime.hpp"
#include "jointnet/dds/realtime_cli.hpp"
#include "jointnet/dds/shutdown.hpp"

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
  std::optional<int> domain;
  std::string qos_file;
  std::string profile = kDefaultParticipantProfile;
  std::string qos_variant;
  RealtimeOptions realtime;
  int count = 10000;
  int warmup = 500;
  int timeout_ms = 10000;
  std::string json;
};

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return NAN;
  const double idx = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(idx));
  const auto hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (idx - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

ParticipantOptions participant_options(const Options& o, const char* name) {
  ParticipantOptions p;
  p.name = name;
  p.domain = resolve_domain(o.domain);
  p.qos_file = o.qos_file;
  p.profile = o.profile;
  p.qos_variant = o.qos_variant;
  return p;
}

int run_pong(const Options& o, Notifier& wake, const ShutdownSignal& shutdown) {
  Participant participant(participant_options(o, "jointnet-pong"));
  Reader<PingTopic> in(participant, &wake);
  Writer<PongTopic> out(participant);
  Received<StateSample> s;
  while (!shutdown.requested()) {
    const std::uint64_t seen = wake.generation();
    if (!in.take(s)) {
      wake.wait_until(seen, std::chrono::steady_clock::now() + std::chrono::seconds(1));
      continue;
    }
    CommandSample c;
    c.joint_id = s.value.joint_id;
    c.tick = s.value.tick;
    c.state_publish_ns = s.value.publish_ns;
    c.receive_ns = s.receive_ns;
    c.publish_ns = monotonic_ns();
    out.write(c);
  }
  return 0;
}

int run_ping(const Options& o, Notifier& wake, const ShutdownSignal& shutdown) {
  Participant participant(participant_options(o, "jointnet-ping"));
  Writer<PingTopic> out(participant);
  Reader<PongTopic> in(participant, &wake);
  const auto match_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (!out.wait_for_matched(1, match_timeout) || !in.wait_for_matched(1, match_timeout)) {
    std::cerr << "jointnet-pingpong: no pong matched within " << o.timeout_ms << " ms\n";
    return 2;
  }
  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(o.count));
  int lost = 0;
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
      ++lost;
      continue;
    }
    if (i >= o.warmup) rtt_us.push_back(static_cast<double>(now - s.publish_ns) * 1e-3);
  }
  const double wall_s = static_cast<double>(monotonic_ns() - start_ns) * 1e-9;
  std::vector<double> sorted = rtt_us;
  std::sort(sorted.begin(), sorted.end());
  const double p50 = percentile(sorted, 50), p90 = percentile(sorted, 90),
               p99 = percentile(sorted, 99), p999 = percentile(sorted, 99.9),
               max = sorted.empty() ? NAN : sorted.back(),
               min = sorted.empty() ? NAN : sorted.front();
  // Serialized sizes of the two messages (the bytes on the wire per hop, as in the loop).
  PingTopic::PubSub ping_type;
  PongTopic::PubSub pong_type;
  const unsigned ping_bytes = ping_type.m_typeSize, pong_bytes = pong_type.m_typeSize;
  const std::string variant = participant.qos_variant().empty() ? "reliable" : participant.qos_variant();
  std::printf(
      "jointnet-pingpong: profile %s, variant %s, %zu round trips (%d lost), payload "
      "JointState %u B / JointCommand %u B\n"
      "  rtt_us min %.1f p50 %.1f p90 %.1f p99 %.1f p99.9 %.1f max %.1f (wall %.2f s)\n",
      o.profile.c_str(), variant.c_str(), sorted.size(), lost, ping_bytes, pong_bytes, min, p50,
      p90, p99, p999, max, wall_s);
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    f << "{\"profile\": \"" << o.profile << "\", \"qos_variant\": \"" << variant
      << "\", \"round_trips\": " << sorted.size() << ", \"lost\": " << lost
      << ", \"ping_bytes\": " << ping_bytes << ", \"pong_bytes\": " << pong_bytes
      << ", \"rtt_us\": {\"min\": " << min << ", \"p50\": " << p50
      << ", \"p90\": " << p90 << ", \"p99\": " << p99 << ", \"p999\": " << p999
      << ", \"max\": " << max << "}, \"wall_s\": " << wall_s << "}\n";
    if (!f) throw std::runtime_error("could not write " + o.json);
  }
  return sorted.empty() ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jointnet-pingpong: DDS round-trip floor with the JointState/JointCommand types"};
  Options o;
  app.add_option("--role", o.role, "ping, pong, or both (pong in a child process)")
      ->check(CLI::IsMember({"ping", "pong", "both"}));
  app.add_option("--domain", o.domain, "DDS domain id (default $JOINTNET_DOMAIN or 0)");
  app.add_option("--qos-file", o.qos_file, "QoS XML (default $JOINTNET_QOS_FILE or the tree's)");
  app.add_option("--profile", o.profile, "participant profile (jointnet_default, udp_only, shm_only)");
  app.add_option("--qos-variant", o.qos_variant,
                 "loop QoS variant of the state/command profiles: reliable (default), best_effort, "
                 "datasharing, datasharing_best_effort (default $JOINTNET_QOS_VARIANT)");
  add_realtime_options(app, o.realtime);
  app.add_option("--count", o.count, "measured round trips")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "unmeasured round trips first")->check(CLI::NonNegativeNumber);
  app.add_option("--timeout-ms", o.timeout_ms, "discovery timeout (ms)")->check(CLI::PositiveNumber);
  app.add_option("--json", o.json, "also write the result as JSON to this file");
  CLI11_PARSE(app, argc, argv);

  try {
    // Before any DDS thread exists (threads inherit policy and affinity); reported either way.
    if (const RealtimeReport rt = apply_realtime(o.realtime); !rt.items.empty())
      std::fprintf(stderr, "[jointnet-pingpong %s] %s\n", o.role.c_str(), rt.describe().c_str());
    Notifier wake;
    ShutdownSignal shutdown(wake);
    if (o.role == "pong") return run_pong(o, wake, shutdown);
    if (o.role == "ping") return run_ping(o, wake, shutdown);
    // both: the pong side in a child process (in-process delivery would bypass the transport).
    std::vector<std::string> args = {argv[0], "--role", "pong", "--profile", o.profile};
    if (o.domain) args.insert(args.end(), {"--domain", std::to_string(*o.domain)});
    if (!o.qos_file.empty()) args.insert(args.end(), {"--qos-file", o.qos_file});
    if (!o.qos_variant.empty()) args.insert(args.end(), {"--qos-variant", o.qos_variant});
    if (o.realtime.rt_priority > 0)
      args.insert(args.end(), {"--rt-priority", std::to_string(o.realtime.rt_priority)});
    if (!o.realtime.cpus.empty()) args.insert(args.end(), {"--cpus", o.realtime.cpus});
    if (o.realtime.mlockall) args.push_back("--mlockall");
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
      throw std::runtime_error("could not start the pong process");
    posix_spawnattr_destroy(&attr);
    int rc = 2;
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
  } catch (const std::exception& e) {
    std::cerr << "jointnet-pingpong: error: " << e.what() << "\n";
    return 1;
  }
}
