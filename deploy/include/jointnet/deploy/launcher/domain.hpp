#pragma once
/// The DDS domain of `jointnet run`: a fixed, documented default that outside tools can be pointed
/// at (ROS 2's default domain, so `ros2 topic echo /joint_states` needs no ROS_DOMAIN_ID), and a
/// claim on it so that two runs on one host never share a domain.

#include <optional>
#include <string>

namespace jointnet::deploy {

/// The domain `jointnet run` uses when neither --domain nor $JOINTNET_DOMAIN names one: 0, ROS 2's
/// default ROS_DOMAIN_ID. When another run on this host holds it, the next free one is taken.
inline constexpr int kDefaultRunDomain = 0;
/// How many domains after kDefaultRunDomain are tried before giving up.
inline constexpr int kRunDomainsTried = 100;

/// A run's claim on its domain id on this host: an advisory lock (flock) on
/// /dev/shm/jointnet_domain_<d>.lock, held while the object lives and released by the kernel when
/// the process ends however it ends (no stale claims). The destructor also removes the file; a
/// killed run leaves it (unlocked, so not a claim) for the next run of that domain to remove.
/// Movable, not copyable.
class DomainClaim {
 public:
  /// `requested` (--domain), else $JOINTNET_DOMAIN: that domain, used as it is (claimed when
  /// possible, so that runs without a request avoid it). Neither: kDefaultRunDomain, or the first
  /// of the kRunDomainsTried after it that no other run on this host claims. Throws ConfigError on
  /// a bad request or $JOINTNET_DOMAIN (dds::resolve_domain), jointnet::Error when every domain
  /// tried is claimed.
  explicit DomainClaim(std::optional<int> requested);
  ~DomainClaim();
  DomainClaim(DomainClaim&& other) noexcept;
  DomainClaim& operator=(DomainClaim&&) = delete;
  DomainClaim(const DomainClaim&) = delete;
  DomainClaim& operator=(const DomainClaim&) = delete;

  int domain() const noexcept { return domain_; }
  /// True when the default domain was claimed by another run and domain() is another one.
  bool moved() const noexcept { return moved_; }
  /// One line for people: "DDS domain 0 (the default)", "DDS domain 1 (domain 0 is used by
  /// another jointnet run on this host)" or "DDS domain 42 (--domain)".
  std::string describe() const;

 private:
  int domain_ = kDefaultRunDomain;
  int fd_ = -1;
  bool moved_ = false;
  std::string source_;  ///< "--domain", "$JOINTNET_DOMAIN" or "the default"
};

/// Tries to claim `domain` on this host; the lock's file descriptor, or -1 if another process
/// holds it (or the lock file cannot be opened).
int try_claim_domain(int domain) noexcept;

/// Ends a claim made by try_claim_domain (fd < 0: nothing): removes the lock file, then closes
/// `fd` (which releases the lock).
void release_domain_claim(int domain, int fd) noexcept;

/// Removes the claim file of `domain` that a killed run left (`jointnet run` SIGKILLed never runs
/// ~DomainClaim), when no process holds it: claims it, then releases the claim. A held claim is
/// left alone. True if no claim file of `domain` is left. Never throws.
bool remove_stale_domain_claim(int domain) noexcept;

}  // namespace jointnet::deploy
