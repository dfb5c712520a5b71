#include "jointnet/deploy/launcher/plot.hpp"

#include <unistd.h>

#include <algorithm>
#include <exception>
#include <fstream>
#include <system_error>

#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/paths.hpp"

namespace jointnet::deploy {

namespace fs = std::filesystem;

namespace {

/// Starts /usr/bin/python3 share/jointnet/plot/`script` `args`...: the child, or null and `why`.
std::unique_ptr<ChildProcess> start_script(const std::string& script,
                                           const std::vector<std::string>& args,
                                           const fs::path& log, std::string& why) {
  const fs::path python = "/usr/bin/python3";
  fs::path path;
  try {
    path = plot_script(script);
  } catch (const std::exception& e) {
    why = std::string("no plots: ") + e.what();
    return nullptr;
  }
  if (::access(python.c_str(), X_OK) != 0 || !fs::exists(path)) {
    why = "no " + python.string() + " or " + path.string() + ": no plots";
    return nullptr;
  }
  std::vector<std::string> argv{python.string(), path.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  try {
    return std::make_unique<ChildProcess>(script, argv, log);
  } catch (const std::exception& e) {
    why = e.what();
    return nullptr;
  }
}

/// Waits up to `timeout` for a started script: how it ended.
PlotRun wait_for_script(ChildProcess& p, const std::string& script, const fs::path& log,
                        std::chrono::seconds timeout) {
  const auto rc = p.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(timeout));
  if (!rc) {
    p.stop();
    return {false, script + " did not finish within " + std::to_string(timeout.count()) +
                       " s; see " + log.string()};
  }
  if (*rc != 0)
    return {false, script + " failed (status " + std::to_string(*rc) + "), see " + log.string()};
  return {true, ""};
}

}  // namespace

PlotRun run_plot_script(const std::string& script, const std::vector<std::string>& args,
                        const fs::path& log, std::chrono::seconds timeout) {
  std::string why;
  const std::unique_ptr<ChildProcess> p = start_script(script, args, log, why);
  if (!p) return {false, why};
  return wait_for_script(*p, script, log, timeout);
}

PendingPlot::PendingPlot(const std::string& script, const std::vector<std::string>& args,
                         const fs::path& log, fs::path start_file)
    : script_(script), log_(log), start_file_(std::move(start_file)) {
  std::error_code ec;
  fs::remove(start_file_, ec);  // an earlier run's
  std::vector<std::string> argv = args;
  argv.insert(argv.end(), {"--start-when", start_file_.string()});
  child_ = start_script(script, argv, log, warning_);
}

PendingPlot::~PendingPlot() {
  child_.reset();  // stops it if it still waits
  std::error_code ec;
  fs::remove(start_file_, ec);
}

PlotRun PendingPlot::run(std::chrono::seconds timeout) {
  if (!child_) return {false, warning_};
  {
    std::ofstream touch(start_file_);
    if (!touch) {
      child_->stop();
      return {false, "cannot create " + start_file_.string() + ": no plots"};
    }
  }
  return wait_for_script(*child_, script_, log_, timeout);
}

std::vector<std::string> files_with_extension(const fs::path& dir, const std::string& extension) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == extension) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace jointnet::deploy
