#pragma once
/// The one error type of jointnet and the one exit-code enum of every executable (the nodes and
/// the `jointnet` CLI). Header-only, no dependencies: every component, pure libraries included,
/// throws these (target jointnet::base).
///
/// Rules (docs/ARCHITECTURE.md, "Conventions"): configuration, loading and design throw an Error
/// whose message a user can act on (the file, the field or option, the value, what was expected);
/// the control loop returns a status and never throws; main() maps an Error to its exit code.

#include <stdexcept>
#include <string>

namespace jointnet {

/// Exit codes of every jointnet executable. A script may rely on these values.
enum class ExitCode : int {
  kOk = 0,
  kError = 1,            ///< any failure not listed below (bad input, I/O); message on stderr
  kSwapRefused = 2,      ///< `jointnet swap`: a check refused the set; nothing was sent
  kSwapAborted = 3,      ///< `jointnet swap`: an agent did not stage in time; no joint switched
  kSwapLate = 4,         ///< `jointnet swap`: committed, a joint switched at another tick
  kSwapBusy = 5,         ///< `jointnet swap`: another swap was in flight
  kChecksFailed = 6,     ///< the run completed but one of its checks failed
  kNotDiscovered = 7,    ///< the peers a node needs were not matched / did not answer in time
  kLockstepTimeout = 8,  ///< lockstep: the n commands of a tick did not all arrive in time
  kSolverFailed = 9,     ///< CVODE or CSDP failed (the log names the library's own code)
  kTeardownHung = 10,    ///< the work was done, but deleting a DDS entity hung (dds/teardown.hpp)
  kUsage = 64,           ///< bad command line (unknown flag, bad option value)
  kInterrupted = 130,    ///< SIGINT/SIGTERM before the work was done
};

/// The process exit status of `code`.
constexpr int to_int(ExitCode code) noexcept { return static_cast<int>(code); }

/// "ok", "error", "swap refused", ... (for logs and summaries).
constexpr const char* to_string(ExitCode code) noexcept {
  switch (code) {
    case ExitCode::kOk:
      return "ok";
    case ExitCode::kError:
      return "error";
    case ExitCode::kSwapRefused:
      return "swap refused";
    case ExitCode::kSwapAborted:
      return "swap aborted";
    case ExitCode::kSwapLate:
      return "swap late";
    case ExitCode::kSwapBusy:
      return "swap busy";
    case ExitCode::kChecksFailed:
      return "checks failed";
    case ExitCode::kNotDiscovered:
      return "peers not discovered";
    case ExitCode::kLockstepTimeout:
      return "lockstep timeout";
    case ExitCode::kSolverFailed:
      return "solver failed";
    case ExitCode::kTeardownHung:
      return "DDS teardown hung";
    case ExitCode::kUsage:
      return "usage";
    case ExitCode::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

/// Every error jointnet throws on purpose. The exit code says what kind it is; main() returns it.
class Error : public std::runtime_error {
 public:
  Error(ExitCode exit_code, const std::string& what)
      : std::runtime_error(what), exit_code_(exit_code) {}
  ExitCode exit_code() const noexcept { return exit_code_; }

 private:
  ExitCode exit_code_;
};

/// Bad user input (robot description, CSV, gains or experiment file, option value). The message
/// names the file, the field or option, the value, and what was expected.
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error(ExitCode::kError, what) {}
};

/// A numerical library failed (CVODE in the plant, CSDP in the designer); `code()` is the
/// library's own return flag (e.g. CVODE's CV_TOO_MUCH_WORK = -1, CSDP's easy_sdp code).
class SolverError : public Error {
 public:
  SolverError(const std::string& what, int code)
      : Error(ExitCode::kSolverFailed, what), code_(code) {}
  int code() const noexcept { return code_; }

 private:
  int code_;
};

/// Peers were not found or did not answer within a timeout (discovery, acknowledgement, reply).
class TimeoutError : public Error {
 public:
  explicit TimeoutError(const std::string& what) : Error(ExitCode::kNotDiscovered, what) {}
};

}  // namespace jointnet
