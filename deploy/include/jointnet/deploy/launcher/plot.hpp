#pragma once
/// The plot scripts (share/jointnet/plot/*.py, matplotlib) run one way for every experiment:
/// /usr/bin/python3 SCRIPT ARGS... as a child process (no shell), its output in a log file.

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace jointnet::deploy {

class ChildProcess;

/// How a plot script ended.
struct PlotRun {
  bool ok = false;      ///< it ran and exited 0
  std::string warning;  ///< why not (no python3, no script, exit status, timeout; the log named)
};

/// Runs share/jointnet/plot/`script` (e.g. "plot_run.py") with `args` under /usr/bin/python3,
/// stdout and stderr to `log`, and waits up to `timeout`. Never throws for a failed plot: the
/// reason is in the result (plots are an extra, not the measurement).
PlotRun run_plot_script(const std::string& script, const std::vector<std::string>& args,
                        const std::filesystem::path& log,
                        std::chrono::seconds timeout = std::chrono::seconds(600));

/// A plot script started before its input exists, so that its own start-up (python3 and the
/// numpy and matplotlib imports: 0.2-0.4 s, part of every run's end-to-end time) overlaps the
/// run: it gets `--start-when START_FILE` after `args` and waits for that file; run() creates the
/// file and waits for the script. Never throws: a script that cannot start is run()'s warning.
class PendingPlot {
 public:
  PendingPlot(const std::string& script, const std::vector<std::string>& args,
              const std::filesystem::path& log, std::filesystem::path start_file);
  /// Stops the script if it still waits (the run failed) and removes the start file.
  ~PendingPlot();
  PendingPlot(const PendingPlot&) = delete;
  PendingPlot& operator=(const PendingPlot&) = delete;

  /// Lets the script go and waits up to `timeout` for it, as run_plot_script does.
  PlotRun run(std::chrono::seconds timeout = std::chrono::seconds(600));

 private:
  std::string script_;
  std::filesystem::path log_, start_file_;
  std::unique_ptr<ChildProcess> child_;
  std::string warning_;  ///< why it did not start (then child_ is null)
};

/// The names of the files in `dir` with extension `extension` (e.g. ".png"), sorted.
std::vector<std::string> files_with_extension(const std::filesystem::path& dir,
                                              const std::string& extension);

}  // namespace jointnet::deploy
