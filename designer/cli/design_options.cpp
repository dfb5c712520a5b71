#include "design_options.hpp"

#include "jointnet/designer/design.hpp"
#include "jointnet/error.hpp"

namespace jointnet::designer {

std::vector<CLI::Option*> add_design_options(CLI::App& cmd, DesignChoice& choice,
                                             const std::string& method_names) {
  const std::string method_option = method_names.substr(0, method_names.find(','));
  std::vector<CLI::Option*> added;
  added.push_back(cmd.add_option_function<std::string>(
      method_names,
      [&choice, method_option](const std::string& s) {
        choice.method = parse_method(s, method_option);
      },
      "decentralized gains by lmi (the paper's LMI-LQR, the default) | structured-h2 (the true "
      "H2 cost minimized over per-joint gains)"));
  added.push_back(cmd.add_option_function<std::string>(
      "--h2-start",
      [&choice](const std::string& s) { choice.h2_start = parse_h2_start(s, "--h2-start"); },
      "structured-h2 start: auto (the LMI up to 8 joints, else the per-joint LQR or, where it is "
      "unstable, another block-diagonal start; the default) | lmi | per-joint-lqr"));
  added.push_back(cmd.add_option_function<int>(
      "--design-delay",
      [&choice](int d) {
        if (d < 0 || d > 200)
          throw ConfigError("--design-delay: expected 0..200 samples, got " + std::to_string(d));
        choice.delay_samples = d;
      },
      "structured-h2: design for D samples of command delay (0..200)"));
  added.push_back(cmd.add_flag("--design-with-estimator", choice.with_estimator,
                               "structured-h2: design with the plant's velocity estimator in the "
                               "loop"));
  added.push_back(cmd.add_flag(
      "!--no-link-velocity", choice.link_velocity,
      "structured-h2: Kd = 0 (no link velocity feedback; the 5-gain format unchanged)"));
  return added;
}

}  // namespace jointnet::designer
