#include "jointnet/dds/shm_cleanup.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <string>
#include <system_error>

namespace jointnet::dds {

bool clean_shm() noexcept {
  const int rc = std::system("fastdds shm clean >/dev/null 2>&1");
  return rc == 0;
}

DeadShmPortGuard::DeadShmPortGuard(int domain) noexcept {
  // RTPS port mapping (PB 7400, DG 250): every port of domain d is in [7400 + 250 d, + 250).
  const int first = 7400 + 250 * domain, last = first + 250;
  std::error_code ec;
  const std::string prefix = "fastrtps_port", suffix = "_el";
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string digits =
        name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const int port = std::stoi(digits);
    if (port < first || port >= last) continue;
    // Fast DDS's own test: a port is dead when its _el file exists and nobody holds its flock.
    const int fd = ::open(entry.path().c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);  // a live owner holds it
      continue;
    }
    fds_.push_back(fd);
    ports_.push_back(port);
  }
}

DeadShmPortGuard::~DeadShmPortGuard() {
  for (const int fd : fds_) ::close(fd);  // releases the lock; the file stays (still dead)
}

namespace {

/// Opens `path` and takes its flock without waiting: the descriptor, -1 when the file does not
/// exist, -2 when a live process holds a lock on it (exclusive or shared).
int lock_if_dead(const std::string& path) noexcept {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -2;
  }
  return fd;
}

}  // namespace

int remove_dead_domain_shm(int domain) noexcept {
  if (domain < 0 || domain > 232) return 0;
  const int first = 7400 + 250 * domain;
  int removed = 0;
  for (int port = first; port < first + 250; ++port) {
    const std::string base = "/dev/shm/fastrtps_port" + std::to_string(port);
    const std::string names[] = {base, base + "_el", base + "_sl",
                                 "/dev/shm/sem.fastrtps_port" + std::to_string(port) + "_mutex"};
    std::error_code ec;
    if (std::none_of(std::begin(names), std::end(names),
                     [&](const std::string& n) { return std::filesystem::exists(n, ec); }))
      continue;
    const int el = lock_if_dead(names[1]);
    const int sl = el == -2 ? -1 : lock_if_dead(names[2]);
    if (el != -2 && sl != -2) {  // no live owner: remove the port's files, its locks held
      for (const std::string& n : names)
        if (::unlink(n.c_str()) == 0) ++removed;
    }
    if (el >= 0) ::close(el);
    if (sl >= 0) ::close(sl);
  }
  return removed;
}

int count_shm_files() noexcept {
  std::error_code ec;
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", ec)) {
    if (entry.path().filename().string().rfind("fastrtps_", 0) == 0) ++n;
  }
  return n;
}

}  // namespace jointnet::dds
