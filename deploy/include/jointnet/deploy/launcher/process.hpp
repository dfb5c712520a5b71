#pragma once
/// Child processes for the launcher: each in its own process group, its output in a log file,
/// stopped with SIGTERM (then SIGKILL) to the whole group.

#include <sys/types.h>
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace jointnet::deploy {

class ChildProcess {
 public:
  /// Starts argv[0] (a path) with argv, in a new process group, with all signals unblocked,
  /// stdout to `stdout_path` (or the log) and stderr to `log_path`. Throws jointnet::Error
  /// naming the program if it cannot be started (fork failure, file not executable).
  /// The child gets SIGTERM when the thread that started it ends (PR_SET_PDEATHSIG), so a
  /// crashed or killed launcher leaves no node behind: start children from a long-lived thread.
  ChildProcess(std::string name, const std::vector<std::string>& argv,
               const std::filesystem::path& log_path,
               const std::filesystem::path& stdout_path = {});
  ~ChildProcess();  ///< stops the group if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  const std::filesystem::path& log_path() const { return log_; }
  /// Where its stdout goes (the log unless a separate file was given).
  const std::filesystem::path& stdout_path() const { return stdout_; }

  /// Non-blocking: the exit status if it has ended (exit code, or 128 + signal).
  std::optional<int> poll();
  /// Waits up to `timeout`; nullopt if still running.
  std::optional<int> wait_for(std::chrono::milliseconds timeout);
  /// SIGTERM to the group, then SIGKILL after `grace`. Returns the exit status.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  /// Sends `sig` to its process group (if still running).
  void signal(int sig);
  /// The last `max_lines` lines of the log, indented, and under them the explanation of a known
  /// abort anywhere in the log (known_abort_hint), if there is one.
  std::string log_tail(int max_lines = 15) const;
  /// The whole log (stderr) as written so far.
  std::string log() const;
  /// Waits until the log contains `text`: true if it does (also when the process has ended, if
  /// the text is there), false after `timeout` or when it ended without it.
  bool wait_for_log(const std::string& text, std::chrono::milliseconds timeout);

 private:
  std::string name_;
  pid_t pid_ = -1;
  std::filesystem::path log_;
  std::filesystem::path stdout_;
  std::optional<int> status_;
};

/// What a line of a node's log means when it is a known abort outside jointnet's code: one
/// sentence, or "" for any other line. Known: Fast DDS 2.9's lease-check race, the assertion in
/// PDP::check_remote_participant_liveliness (status 134 when a peer leaves; deploy/README.md,
/// "Fast DDS's event thread").
std::string known_abort_hint(const std::string& line);

/// How the launcher reads a node's exit status once it asked the node to stop.
enum class StopVerdict {
  kClean,         ///< 0, 130 or 128 + SIGTERM: stopped as asked
  kTeardownHung,  ///< ExitCode::kTeardownHung: the work was done; deleting its DDS entities hung
                  ///< and the node's own watchdog ended it (jointnet/dds/teardown.hpp). Warned
                  ///< of, not a failure.
  kFailed,        ///< anything else (a crash, SIGKILL after the grace, an error code)
};
StopVerdict stop_verdict(int status) noexcept;

/// Finds a jointnet executable (e.g. "jointnet-agent"): next to the running program, in the
/// build tree's component folders (../agents, ../plant, ../designer, ../deploy), ../bin, or on
/// PATH.
/// Throws jointnet::Error listing where it looked.
std::filesystem::path find_executable(const std::string& name);

}  // namespace jointnet::deploy
