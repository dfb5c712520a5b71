// Test helper of shm_kill_test (not a product tool): one DDS participant from a profile of the
// project's XML (default: jointnet_default) on the test's own topic, as
//   --role write: writes CommandSample{joint_id = --source, tick = 1, 2, ...} every --period-us
//                 microseconds (0: as fast as it can, so that a SIGKILL is likely to land inside
//                 Fast DDS's send path) once --readers readers matched, until signalled; prints
//                 "writing" when it starts;
//   --role read:  counts the samples of each source and prints every 10 ms, flushed,
//                 "counts <ms since start> <samples of source 1> <samples of any other source>".
// Exit codes as jointnet/error.hpp: usage 64, discovery 7.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <fastdds/dds/log/Log.hpp>

#include "jointnet/dds/participant.hpp"
#include "jointnet/node/shutdown.hpp"

namespace {

namespace jd = jointnet::dds;
constexpr const char* kTopic = "jointnet_test_shm_kill";

int usage(const std::string& why) {
  std::fprintf(stderr,
               "shm_kill_writer: %s\nusage: shm_kill_writer --role write|read --domain D "
               "[--source ID --period-us P] [--readers N] [--profile NAME]\n",
               why.c_str());
  return 64;
}

int write(jd::Participant& participant, const jointnet::node::ShutdownSignal& shutdown, int source,
          long period_us, int readers) {
  jd::Writer<jd::CommandTopic> writer(participant, kTopic, "command_writer");
  if (!writer.wait_for_matched(readers, std::chrono::seconds(30))) {
    std::fprintf(stderr, "shm_kill_writer %d: no reader matched in 30 s\n", source);
    return 7;
  }
  std::printf("writing\n");
  std::fflush(stdout);
  jd::CommandSample s;
  s.joint_id = static_cast<std::uint16_t>(source);
  auto next = std::chrono::steady_clock::now();
  while (!shutdown.requested()) {
    ++s.tick;
    s.publish_ns = jd::monotonic_ns();
    writer.write(s);
    if (period_us > 0) {
      next += std::chrono::microseconds(period_us);
      std::this_thread::sleep_until(next);
    }
  }
  return 0;
}

int read(jd::Participant& participant, const jointnet::node::ShutdownSignal& shutdown) {
  jd::Reader<jd::CommandTopic> reader(participant, kTopic, nullptr, "command_reader", 4096);
  const auto t0 = std::chrono::steady_clock::now();
  unsigned long long from_1 = 0, from_others = 0;
  jd::Received<jd::CommandSample> s;
  while (!shutdown.requested()) {
    while (reader.take(s)) ++(s.value.joint_id == 1 ? from_1 : from_others);
    const auto now = std::chrono::steady_clock::now();
    std::printf("counts %lld %llu %llu\n",
                static_cast<long long>(
                    std::chrono::duration_cast<std::chrono::milliseconds>(now - t0).count()),
                from_1, from_others);
    std::fflush(stdout);
    std::this_thread::sleep_until(now + std::chrono::milliseconds(10));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = -1, source = -1, readers = 1;
  long period_us = -1;
  std::string role, profile = jd::kDefaultParticipantProfile;
  for (int i = 1; i < argc; i += 2) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return usage("option " + k + " needs a value");
    const char* v = argv[i + 1];
    if (k == "--role")
      role = v;
    else if (k == "--domain")
      domain = std::atoi(v);
    else if (k == "--source")
      source = std::atoi(v);
    else if (k == "--period-us")
      period_us = std::atol(v);
    else if (k == "--readers")
      readers = std::atoi(v);
    else if (k == "--profile")
      profile = v;
    else
      return usage("unknown option " + k);
  }
  if (domain < 0 || (role != "write" && role != "read"))
    return usage("--role write|read and --domain are required");
  if (role == "write" && (source < 1 || source > 65535 || period_us < 0 || readers < 1))
    return usage("--role write needs --source (1..65535) and --period-us (>= 0)");
  // Fast DDS's own warnings (its SHM transport says there when a port failed and was rebuilt).
  eprosima::fastdds::dds::Log::SetVerbosity(eprosima::fastdds::dds::Log::Warning);
  try {
    jd::Notifier wake;
    const jointnet::node::ShutdownSignal shutdown(wake);
    jd::Participant participant(jd::ParticipantOptions(
        "shm-kill-" + role + "-" + std::to_string(source), domain, {}, profile));
    return role == "write" ? write(participant, shutdown, source, period_us, readers)
                           : read(participant, shutdown);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shm_kill_writer (%s): %s\n", role.c_str(), e.what());
    return 1;
  }
}
