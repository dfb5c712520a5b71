#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/error.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace jointnet::deploy {

ChildProcess::ChildProcess(std::string name, const std::vector<std::string>& argv,
                           const std::filesystem::path& log_path,
                           const std::filesystem::path& stdout_path)
    : name_(std::move(name)),
      log_(log_path),
      stdout_(stdout_path.empty() ? log_path : stdout_path) {
  if (argv.empty()) throw Error(ExitCode::kError, "ChildProcess " + name_ + ": empty command");
  if (::access(argv[0].c_str(), X_OK) != 0) {
    throw Error(ExitCode::kError, "cannot start " + name_ + ": " + argv[0] +
                                      " is not executable (" + std::strerror(errno) + ")");
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string log = log_path.string();
  const std::string out = stdout_path.empty() ? log : stdout_path.string();
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0)
    throw Error(ExitCode::kError,
                "cannot start " + name_ + ": fork failed: " + std::strerror(errno));
  if (pid_ == 0) {
    // Child: only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    // If the launcher dies (crash, SIGKILL) its children must not live on and talk to the next
    // run on the same DDS domain: SIGTERM when the parent goes (kept across execv).
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(125);  // the parent died before prctl took effect
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    const int err = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int so = out == log ? err : ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (err < 0 || so < 0) ::_exit(126);
    ::dup2(devnull, 0);
    ::dup2(so, 1);
    ::dup2(err, 2);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::setpgid(pid_, pid_);  // also from the parent, so the group exists before we signal it
}

ChildProcess::~ChildProcess() {
  if (!status_) stop(std::chrono::milliseconds(1000));
}

namespace {
int decode(int st) {
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return -1;
}
}  // namespace

std::optional<int> ChildProcess::poll() {
  if (status_) return status_;
  int st = 0;
  const pid_t r = ::waitpid(pid_, &st, WNOHANG);
  if (r == pid_) status_ = decode(st);
  return status_;
}

std::optional<int> ChildProcess::wait_for(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!poll()) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a child, not an event
  }
  return status_;
}

int ChildProcess::stop(std::chrono::milliseconds grace) {
  if (poll()) {
    ::kill(-pid_, SIGKILL);  // leftovers of the group, if any
    return *status_;
  }
  ::kill(-pid_, SIGTERM);
  if (!wait_for(grace)) {
    ::kill(-pid_, SIGKILL);
    wait_for(std::chrono::milliseconds(2000));
  }
  return status_.value_or(-1);
}

void ChildProcess::signal(int sig) {
  if (!poll()) ::kill(-pid_, sig);
}

std::string ChildProcess::log() const {
  std::ifstream in(log_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool ChildProcess::wait_for_log(const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const bool ended = poll().has_value();  // before reading, so nothing written is missed
    if (log().find(text) != std::string::npos) return true;
    if (ended || std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a file, bounded
  }
}

std::string ChildProcess::log_tail(int max_lines) const {
  std::ifstream in(log_);
  std::deque<std::string> lines;
  std::string line, hint;
  while (std::getline(in, line)) {
    if (hint.empty()) hint = known_abort_hint(line);
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > max_lines) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "    " + l + "\n";
  if (!hint.empty()) out += "  " + hint + "\n";
  return out;
}

std::string known_abort_hint(const std::string& line) {
  if (line.find("check_remote_participant_liveliness") != std::string::npos &&
      line.find("Assertion") != std::string::npos)
    return "That is Fast DDS 2.9's lease-check race (an assertion in its discovery code when a "
           "peer leaves), not jointnet's; a node whose event thread is lowered "
           "(--dds-event-thread low) hits it far more often. See deploy/README.md, \"Fast DDS's "
           "event thread\".";
  return {};
}

StopVerdict stop_verdict(int status) noexcept {
  if (status == 0 || status == 130 || status == 128 + SIGTERM) return StopVerdict::kClean;
  if (status == to_int(ExitCode::kTeardownHung)) return StopVerdict::kTeardownHung;
  return StopVerdict::kFailed;
}

std::filesystem::path find_executable(const std::string& name) {
  std::vector<std::filesystem::path> tried;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto dir = self.parent_path();
    // Installed: every executable in bin/. Build tree: build/<component>/<exe>.
    for (const auto& c : {dir / name, dir / ".." / "agents" / name, dir / ".." / "plant" / name,
                          dir / ".." / "designer" / name, dir / ".." / "deploy" / name,
                          dir / ".." / "bin" / name}) {
      tried.push_back(c);
      if (::access(c.c_str(), X_OK) == 0) return std::filesystem::weakly_canonical(c);
    }
  }
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    std::string d;
    while (std::getline(ss, d, ':')) {
      const auto c = std::filesystem::path(d) / name;
      if (::access(c.c_str(), X_OK) == 0) return c;
    }
    tried.emplace_back("$PATH");
  }
  std::string where;
  for (const auto& t : tried) where += (where.empty() ? "" : ", ") + t.string();
  throw Error(ExitCode::kError, "cannot find the executable " + name + " (looked in " + where +
                                    "); build it first (make build)");
}

}  // namespace jointnet::deploy
