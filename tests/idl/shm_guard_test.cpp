// Unit tests of dds::DeadShmPortGuard (issue 12): the shared-memory port files a dead process
// left are held while a participant is created, so the participant takes other port numbers
// (Fast DDS 2.9.1 would reuse them while live senders still write into the dead segment).
// DDS domains 60 (a real participant) and 61 (files only). Every file made here is removed.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"

namespace jointnet::dds {
namespace {

namespace fs = std::filesystem;

int first_port(int domain) { return 7400 + 250 * domain; }

fs::path lock_file(int port) {
  return fs::path("/dev/shm") / ("fastrtps_port" + std::to_string(port) + "_el");
}

/// Creates the lock file of `port` as a killed process leaves it: present, nobody holds it.
void make_dead(int port) { std::ofstream(lock_file(port)).put('\0'); }

/// True if some open file description holds the flock of `port`'s lock file (a live owner, or
/// a guard). Probes with its own descriptor, as Fast DDS does, and leaves the file in place.
bool held(int port) {
  const int fd = ::open(lock_file(port).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);
  return locked;
}

/// The ports of `domain` whose lock file a live owner holds.
std::vector<int> held_ports(int domain) {
  std::vector<int> out;
  for (int p = first_port(domain); p < first_port(domain) + 250; ++p)
    if (fs::exists(lock_file(p)) && held(p)) out.push_back(p);
  return out;
}

class ShmGuard : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const int p : made_) fs::remove(lock_file(p));
    clean_shm();
    // The participant of domain 60 left the mutexes of the ports it could not take.
    remove_dead_domain_shm(60);
    remove_dead_domain_shm(61);
  }
  void dead(int port) {
    make_dead(port);
    made_.push_back(port);
  }
  std::vector<int> made_;
};

TEST_F(ShmGuard, HoldsTheDeadPortFilesOfItsDomainOnlyAndOnlyWhileItLives) {
  constexpr int kDomain = 61;
  const int a = first_port(kDomain) + 200, b = first_port(kDomain) + 201;
  const int live = first_port(kDomain) + 202, other_domain = first_port(kDomain + 1) + 200;
  dead(a);
  dead(b);
  dead(live);
  dead(other_domain);
  // A live owner holds `live`.
  const int owner = ::open(lock_file(live).c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(owner, 0);
  ASSERT_EQ(::flock(owner, LOCK_EX | LOCK_NB), 0);
  // Names that only look like port files are ignored.
  const fs::path odd = "/dev/shm/fastrtps_port" + std::to_string(a) + "x_el";
  std::ofstream(odd).put('\0');
  {
    const DeadShmPortGuard guard(kDomain);
    std::vector<int> got = guard.ports();
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, (std::vector<int>{a, b}));
    EXPECT_TRUE(held(a));
    EXPECT_TRUE(held(b));
    EXPECT_FALSE(held(other_domain));
  }
  // Released, and the dead files stay (later participants avoid them too).
  EXPECT_FALSE(held(a));
  EXPECT_FALSE(held(b));
  EXPECT_TRUE(fs::exists(lock_file(a)));
  EXPECT_TRUE(fs::exists(lock_file(b)));
  EXPECT_TRUE(held(live));
  ::close(owner);
  fs::remove(odd);
  // No dead file of the domain: nothing held.
  for (const int p : {a, b, live}) fs::remove(lock_file(p));
  EXPECT_TRUE(DeadShmPortGuard(kDomain).ports().empty());
}

TEST_F(ShmGuard, AParticipantNeverTakesTheSharedMemoryPortsADeadProcessLeft) {
  constexpr int kDomain = 60;
  clean_shm();
  // The unicast ports the first participant of the domain takes (participant id 0:
  // metatraffic d0 + 2 * 0 = +10, user d3 + 2 * 0 = +11) and the next id's, all left dead.
  const int base = first_port(kDomain);
  for (const int p : {base + 10, base + 11, base + 12, base + 13}) dead(p);
  ParticipantOptions o;
  o.name = "jointnet-shm-guard-test";
  o.domain = kDomain;
  o.profile = "shm_udp";  // the default profile has no shared memory (session 8)
  const Participant participant(o);
  const std::vector<int> ports = held_ports(kDomain);
  ASSERT_FALSE(ports.empty()) << "the participant holds no shared-memory port of domain "
                              << kDomain;
  for (const int p : {base + 10, base + 11, base + 12, base + 13}) {
    EXPECT_EQ(std::count(ports.begin(), ports.end(), p), 0) << "took the dead port " << p;
    EXPECT_TRUE(fs::exists(lock_file(p))) << p;
  }
}

// What a SIGKILLed sender leaves (a port segment whose reader has gone, with its mutex, and no
// lock file) is removed for the given domain only; a port a live process holds is kept.
TEST_F(ShmGuard, RemovesTheDeadPortFilesOfItsDomainOnlyAndKeepsALiveOnesFiles) {
  constexpr int kDomain = 61;
  const int orphan = first_port(kDomain) + 203, stale = first_port(kDomain) + 204;
  const int live = first_port(kDomain) + 205, mutex_only = first_port(kDomain) + 206;
  const int other_domain = first_port(kDomain + 1) + 203;
  const auto segment = [](int p) {
    return fs::path("/dev/shm") / ("fastrtps_port" + std::to_string(p));
  };
  const auto mutex = [](int p) {
    return fs::path("/dev/shm") / ("sem.fastrtps_port" + std::to_string(p) + "_mutex");
  };
  for (const int p : {orphan, stale, live, other_domain}) {
    std::ofstream(segment(p)).put('\0');
    std::ofstream(mutex(p)).put('\0');
  }
  std::ofstream(mutex(mutex_only)).put('\0');
  dead(stale);
  dead(live);
  const int owner = ::open(lock_file(live).c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(owner, 0);
  ASSERT_EQ(::flock(owner, LOCK_EX | LOCK_NB), 0);

  EXPECT_EQ(remove_dead_domain_shm(kDomain), 2 + 3 + 1);
  for (const int p : {orphan, stale, mutex_only}) {
    EXPECT_FALSE(fs::exists(segment(p))) << p;
    EXPECT_FALSE(fs::exists(mutex(p))) << p;
    EXPECT_FALSE(fs::exists(lock_file(p))) << p;
  }
  for (const int p : {live, other_domain}) {
    EXPECT_TRUE(fs::exists(segment(p))) << p;
    EXPECT_TRUE(fs::exists(mutex(p))) << p;
  }
  EXPECT_TRUE(held(live));
  ::close(owner);
  for (const int p : {live, other_domain}) {
    fs::remove(segment(p));
    fs::remove(mutex(p));
  }
  EXPECT_EQ(remove_dead_domain_shm(kDomain), 1);  // live's lock file, dead now
  EXPECT_EQ(remove_dead_domain_shm(kDomain), 0);
}

}  // namespace
}  // namespace jointnet::dds
