// `jointnet run`'s domain (jointnet/deploy/launcher/domain.hpp): the fixed default, the next free
// one when another run on this host holds it, a request used as it is.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "jointnet/deploy/launcher/domain.hpp"
#include "jointnet/error.hpp"

namespace {

using jointnet::deploy::DomainClaim;
using jointnet::deploy::kDefaultRunDomain;

// The claims are per open file (flock), so another DomainClaim in this process is "another run".
TEST(DomainClaim, TheDefaultThenTheNextFreeOneWhileAnotherRunHoldsIt) {
  unsetenv("JOINTNET_DOMAIN");
  std::vector<DomainClaim> held;
  held.emplace_back(std::nullopt);
  const int first = held.back().domain();
  EXPECT_GE(first, kDefaultRunDomain);  // the default, unless a real run on this host holds it
  if (first == kDefaultRunDomain) {
    EXPECT_FALSE(held.back().moved());
  }
  EXPECT_NE(held.back().describe().find("DDS domain " + std::to_string(first)), std::string::npos);
  held.emplace_back(std::nullopt);
  const int second = held.back().domain();
  EXPECT_GT(second, first);
  EXPECT_TRUE(held.back().moved());
  EXPECT_NE(held.back().describe().find("used by another jointnet run"), std::string::npos)
      << held.back().describe();
  held.pop_back();  // released: the next run gets it again
  DomainClaim again(std::nullopt);
  EXPECT_EQ(again.domain(), second);
}

TEST(DomainClaim, AReleasedClaimLeavesNoFileAndAStaleFileIsNoClaim) {
  unsetenv("JOINTNET_DOMAIN");
  const auto path = [](int d) {
    return std::filesystem::path("/dev/shm/jointnet_domain_" + std::to_string(d) + ".lock");
  };
  int d = -1;
  {
    const DomainClaim c(std::nullopt);
    d = c.domain();
    EXPECT_TRUE(std::filesystem::exists(path(d)));
  }
  EXPECT_FALSE(std::filesystem::exists(path(d))) << path(d);
  // A file left by a killed run (unlocked) is no claim; its domain is taken and the file removed.
  std::ofstream(path(d)).put('x');
  {
    const DomainClaim c(std::nullopt);
    EXPECT_EQ(c.domain(), d);
  }
  EXPECT_FALSE(std::filesystem::exists(path(d)));
  // A file opened before its holder released (and unlinked) it gives no claim on the path: the
  // next claim holds the new file, and a third claimant is refused.
  const int early = jointnet::deploy::try_claim_domain(d);
  ASSERT_GE(early, 0);
  const int stale = ::open(path(d).c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(stale, 0);
  jointnet::deploy::release_domain_claim(d, early);
  EXPECT_EQ(::flock(stale, LOCK_EX | LOCK_NB), 0);  // the unlinked file: lockable, worthless
  const int fresh = jointnet::deploy::try_claim_domain(d);
  EXPECT_GE(fresh, 0);
  EXPECT_EQ(jointnet::deploy::try_claim_domain(d), -1);
  ::close(stale);
  jointnet::deploy::release_domain_claim(d, fresh);
  EXPECT_FALSE(std::filesystem::exists(path(d)));
}

// What a SIGKILLed `jointnet run` leaves (its destructor never ran) is removed; a live claim stays.
// Domain 63 (claimed by request; no run uses it by default).
TEST(DomainClaim, AStaleClaimFileIsRemovedAndAHeldOneKept) {
  constexpr int kDomain = 63;
  const std::filesystem::path path = "/dev/shm/jointnet_domain_63.lock";
  {
    const DomainClaim held{std::optional<int>(kDomain)};
    ASSERT_TRUE(std::filesystem::exists(path));
    EXPECT_FALSE(jointnet::deploy::remove_stale_domain_claim(kDomain));
    EXPECT_TRUE(std::filesystem::exists(path)) << "a held claim was removed";
  }
  std::ofstream(path).put('x');  // left by a killed run: unlocked
  EXPECT_TRUE(jointnet::deploy::remove_stale_domain_claim(kDomain));
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(jointnet::deploy::remove_stale_domain_claim(kDomain));  // none: nothing left
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(DomainClaim, AClaimEndsWithItsProcess) {
  unsetenv("JOINTNET_DOMAIN");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  if (child == 0) {
    const DomainClaim c(std::nullopt);
    const int d = c.domain();
    (void)!write(fds[1], &d, sizeof d);
    _exit(0);  // no destructor: the kernel releases the lock
  }
  int d = -1;
  ASSERT_EQ(read(fds[0], &d, sizeof d), static_cast<ssize_t>(sizeof d));
  int st = 0;
  waitpid(child, &st, 0);
  close(fds[0]);
  close(fds[1]);
  const DomainClaim mine(std::nullopt);
  EXPECT_LE(mine.domain(), d);
}

TEST(DomainClaim, ARequestIsUsedAsItIsEvenWhenClaimed) {
  unsetenv("JOINTNET_DOMAIN");
  const DomainClaim a(std::optional<int>(75));
  const DomainClaim b(std::optional<int>(75));
  EXPECT_EQ(a.domain(), 75);
  EXPECT_EQ(b.domain(), 75);
  EXPECT_FALSE(b.moved());
  EXPECT_NE(a.describe().find("--domain"), std::string::npos);
  setenv("JOINTNET_DOMAIN", "76", 1);
  EXPECT_EQ(DomainClaim(std::nullopt).domain(), 76);
  setenv("JOINTNET_DOMAIN", "many", 1);
  EXPECT_THROW(DomainClaim(std::nullopt), jointnet::ConfigError);
  unsetenv("JOINTNET_DOMAIN");
  EXPECT_THROW(DomainClaim(std::optional<int>(500)), jointnet::ConfigError);
}

}  // namespace
