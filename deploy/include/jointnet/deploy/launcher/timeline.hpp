#pragma once
/// Where a run's wall time goes: named instants since the run started (summary.json's
/// "timeline_s"), e.g. "gains designed", "phase 1 running", "plots drawn".

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace jointnet::deploy {

class Timeline {
 public:
  using Clock = std::chrono::steady_clock;

  explicit Timeline(Clock::time_point origin = Clock::now()) : origin_(origin) {}

  /// Records `what` happening now.
  void mark(std::string what) {
    marks_.emplace_back(std::move(what),
                        std::chrono::duration<double>(Clock::now() - origin_).count());
  }

  /// [{"what": ..., "at_s": seconds since the origin}, ...] in the order they were marked.
  nlohmann::json to_json() const {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [what, at] : marks_) out.push_back({{"what", what}, {"at_s", at}});
    return out;
  }

  const std::vector<std::pair<std::string, double>>& marks() const noexcept { return marks_; }

 private:
  Clock::time_point origin_;
  std::vector<std::pair<std::string, double>> marks_;
};

}  // namespace jointnet::deploy
