#pragma once

#include <stdexcept>
#include <string>

namespace jointnet::plant {

/// Bad user input (robot description, CSV, options). The message names the file, the field and
/// the value, and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical routine (CVODE here; CSDP in the designer) failed; the message carries the
/// library's own return code and text.
class SolverError : public std::runtime_error {
 public:
  SolverError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  /// The library's return flag (e.g. CVODE's CV_TOO_MUCH_WORK = -1, CSDP's easy_sdp code).
  int code() const noexcept { return code_; }

 private:
  int code_;
};

}  // namespace jointnet::plant
