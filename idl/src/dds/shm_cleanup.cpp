#include "jointnet/dds/shm_cleanup.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

namespace jointnet::dds {

namespace {

/// `name` found in $PATH (the first executable match), else empty.
std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

/// True if `script` starts with a "#!" line naming python3 (the fastdds tool's
/// "#!/usr/bin/env python3").
bool is_python3_script(const std::string& script) {
  std::ifstream in(script);
  std::string first;
  std::getline(in, first);
  return first.rfind("#!", 0) == 0 && first.find("python3") != std::string::npos;
}

}  // namespace

bool clean_shm() noexcept {
  try {
    const std::string tool = find_in_path("fastdds");
    if (tool.empty()) return false;
    // Debian's fastdds-tools is a Python script for Debian's python3; run it with that
    // interpreter when it exists, not with whatever `env python3` finds first on $PATH (a pyenv
    // shim alone costs ~0.2 s per call, and the launcher and the tests call this often).
    const std::string debian_python = "/usr/bin/python3";
    std::vector<std::string> args;
    if (::access(debian_python.c_str(), X_OK) == 0 && is_python3_script(tool))
      args = {debian_python, tool, "shm", "clean"};
    else
      args = {tool, "shm", "clean"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    if (posix_spawn_file_actions_init(&actions) != 0) return false;
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) return false;
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
      if (errno != EINTR) return false;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
  } catch (...) {
    return false;
  }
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
