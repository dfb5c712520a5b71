#include "jointnet/deploy/launcher/domain.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/error.hpp"

namespace jointnet::deploy {

namespace {

std::string claim_path(int domain) {
  return "/dev/shm/jointnet_domain_" + std::to_string(domain) + ".lock";
}

}  // namespace

int try_claim_domain(int domain) noexcept {
  const std::string path = claim_path(domain);
  // The holder unlinks the file when it releases the claim (release_domain_claim): a lock won on
  // a file that is no longer the one at `path` is worth nothing, so open the path again.
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) return -1;
    ::fchmod(fd, 0666);  // other users' runs may claim it too (umask would narrow it)
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      return -1;
    }
    struct stat held {};
    struct stat named {};
    if (::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 &&
        held.st_ino == named.st_ino && held.st_dev == named.st_dev)
      return fd;
    ::close(fd);  // unlinked by its last holder between our open and our lock: try again
  }
  return -1;
}

void release_domain_claim(int domain, int fd) noexcept {
  if (fd < 0) return;
  // Unlinked while still locked: a process that opened it before cannot keep a claim on it
  // (try_claim_domain checks the path still names its file). A killed holder leaves the file;
  // the next run that claims the domain removes it when it ends.
  ::unlink(claim_path(domain).c_str());
  ::close(fd);
}

bool remove_stale_domain_claim(int domain) noexcept {
  const int fd = try_claim_domain(domain);
  if (fd < 0) return false;
  release_domain_claim(domain, fd);
  return true;
}

DomainClaim::DomainClaim(std::optional<int> requested) {
  if (requested || std::getenv("JOINTNET_DOMAIN") != nullptr) {
    source_ = requested ? "--domain" : "$JOINTNET_DOMAIN";
    domain_ = dds::resolve_domain(requested);
    fd_ = try_claim_domain(domain_);
    return;
  }
  source_ = "the default";
  for (int d = kDefaultRunDomain; d < kDefaultRunDomain + kRunDomainsTried; ++d) {
    fd_ = try_claim_domain(d);
    if (fd_ >= 0) {
      domain_ = d;
      moved_ = d != kDefaultRunDomain;
      return;
    }
  }
  throw Error(
      ExitCode::kError,
      "DDS domains " + std::to_string(kDefaultRunDomain) + ".." +
          std::to_string(kDefaultRunDomain + kRunDomainsTried - 1) +
          " are all used by other jointnet runs on this host (/dev/shm/jointnet_domain_*.lock);"
          " give one with --domain");
}

DomainClaim::~DomainClaim() { release_domain_claim(domain_, fd_); }

DomainClaim::DomainClaim(DomainClaim&& other) noexcept
    : domain_(other.domain_),
      fd_(other.fd_),
      moved_(other.moved_),
      source_(std::move(other.source_)) {
  other.fd_ = -1;
}

std::string DomainClaim::describe() const {
  std::string s = "DDS domain " + std::to_string(domain_);
  if (moved_)
    return s + " (domain " + std::to_string(kDefaultRunDomain) +
           ", the default, is used by another jointnet run on this host)";
  return s + " (" + source_ + ")";
}

}  // namespace jointnet::deploy
