// A sender SIGKILLed inside its DDS send path must not stop the other senders' samples, nor take
// their reader down (issue 12, session 8; DDS domain 66). Real processes over real DDS, from the
// project's default participant profile: a reader process, a steady writer at 1 kHz, and a
// flooding writer (it writes as fast as it can, so that the kill lands inside Fast DDS's send
// path) killed with SIGKILL 5-50 ms after it started writing, again and again. After every kill
// the steady writer's samples must go on reaching the reader.
//
// The mechanism (NOTES.md, session 8): Fast DDS 2.9's shared-memory transport guards each port
// with a process-shared mutex that is not robust; a sender killed while it holds one leaves it
// locked, every other sender to that port and the port's reader then wait 1 s per lock attempt,
// and a lock timeout thrown in a Fast DDS thread can abort the reader. With the shared-memory
// profile (JOINTNET_TEST_SHM_KILL_PROFILE=shm_udp) this test fails within a few rounds; the
// default profile (UDP loopback only since session 8) must pass it.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "domain_cleanup.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/deploy/launcher/process.hpp"

namespace {

using namespace std::chrono_literals;
using jointnet::deploy::ChildProcess;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 66;
const std::string kHelper = std::string(JOINTNET_BINARY_DIR) + "/tests/shm_kill_writer";

std::string profile() {
  const char* p = std::getenv("JOINTNET_TEST_SHM_KILL_PROFILE");
  return p != nullptr && *p != '\0' ? p : jointnet::dds::kDefaultParticipantProfile;
}

std::unique_ptr<ChildProcess> spawn(const std::string& name, std::vector<std::string> args) {
  args.insert(args.begin(), kHelper);
  for (const std::string& a :
       {std::string("--domain"), std::to_string(kDomain), std::string("--profile"), profile()})
    args.push_back(a);
  const std::string dir = ::testing::TempDir() + "/shm_kill_" + name;
  return std::make_unique<ChildProcess>(name, args, dir + ".log", dir + ".out");
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The steady writer's sample count in the reader's last "counts" line (-1: none yet).
long long steady_count(const ChildProcess& reader) {
  const std::string out = slurp(reader.stdout_path().string());
  const auto at = out.rfind("counts ", out.size() > 1 ? out.size() - 2 : 0);
  if (at == std::string::npos) return -1;
  long long ms = 0, from_1 = -1, others = 0;
  if (std::sscanf(out.c_str() + at, "counts %lld %lld %lld", &ms, &from_1, &others) != 3) return -1;
  return from_1;
}

/// Every thread's stack of `pid` (gdb, if installed), for a failure message.
std::string stacks(const ChildProcess& p) {
  const std::string cmd = "timeout 60 gdb -p " + std::to_string(p.pid()) +
                          " -batch -ex 'thread apply all bt' 2>/dev/null | grep '^#\\|^Thread'";
  std::string text = "--- stacks of " + p.name() + " (pid " + std::to_string(p.pid()) + ")\n";
  if (FILE* f = popen(cmd.c_str(), "r")) {
    char line[512];
    while (std::fgets(line, sizeof line, f) != nullptr) text += line;
    pclose(f);
  }
  return text;
}

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(ShmKill, ASenderKilledInsideItsWriteNeverStopsTheOtherSendersSamplesNorTheirReader) {
  const jointnet::cli_test::DomainCleanup cleanup{kDomain};  // what the killed writers left
  std::printf("[ profile ] %s\n", profile().c_str());
  auto reader = spawn("reader", {"--role", "read"});
  auto steady = spawn("steady", {"--role", "write", "--source", "1", "--period-us", "1000"});
  ASSERT_TRUE(wait_for([&] { return steady_count(*reader) > 0; }, 30s))
      << "the steady writer's samples never reached the reader\n"
      << reader->log() << steady->log();

  constexpr int kRounds = 150;  // about 0.1-0.2 s each
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> after_ms(5, 50);
  for (int round = 1; round <= kRounds; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    auto flood = spawn("flood" + std::to_string(round),
                       {"--role", "write", "--source", "2", "--period-us", "0"});
    ASSERT_TRUE(wait_for(
        [&] { return slurp(flood->stdout_path().string()).find("writing") != std::string::npos; },
        30s))
        << flood->log();
    std::this_thread::sleep_for(std::chrono::milliseconds(after_ms(rng)));
    flood->signal(SIGKILL);
    ASSERT_EQ(flood->wait_for(10s), 128 + SIGKILL);
    // The steady writer's next 20 samples (20 ms at 1 kHz) within 500 ms: half the 1 s a lock
    // left by the killed writer costs every sender to the port, 25 times what a loaded machine
    // needs for them.
    const long long before = steady_count(*reader);
    const auto killed = Clock::now();
    const bool flowing = wait_for([&] { return steady_count(*reader) >= before + 20; }, 500ms);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - killed).count();
    if (!flowing || reader->poll() || steady->poll()) {
      ADD_FAILURE() << "after the kill the steady writer's samples stopped (" << before << " -> "
                    << steady_count(*reader) << " in " << ms << " ms); reader "
                    << (reader->poll() ? "ended" : "alive") << ", steady writer "
                    << (steady->poll() ? "ended" : "alive") << "\n"
                    << reader->log_tail(10) << steady->log_tail(10)
                    << (reader->poll() ? "" : stacks(*reader))
                    << (steady->poll() ? "" : stacks(*steady));
      break;
    }
  }
  EXPECT_FALSE(reader->poll()) << "the reader ended: " << reader->log();
  EXPECT_FALSE(steady->poll()) << "the steady writer ended: " << steady->log();
  EXPECT_EQ(steady->stop(), 0) << steady->log();
  EXPECT_EQ(reader->stop(), 0) << reader->log();
}

}  // namespace
