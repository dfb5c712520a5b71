#include "jointnet/designer/gain_source.hpp"

#include <cmath>
#include <utility>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/errors.hpp"
#include "jointnet/plant/sensors.hpp"
#include "jointnet/text.hpp"

namespace jointnet::designer {

namespace {

std::string join_values(const std::vector<std::string>& values) {
  std::string s;
  for (const auto& v : values) s += (s.empty() ? "" : ",") + v;
  return s;
}

}  // namespace

DesignWeights apply_weight_overrides(DesignWeights w, const std::string& spec, int n) {
  if (n < 1) throw ConfigError("--set: " + std::to_string(n) + " joints");
  // Group the comma-separated tokens: KEY=v1 then further values until the next KEY=.
  std::vector<std::pair<std::string, std::vector<std::string>>> items;
  for (const std::string& raw : split(spec, ',')) {
    const std::string tok = trim(raw);
    const auto eq = tok.find('=');
    if (eq != std::string::npos) {
      items.push_back({trim(tok.substr(0, eq)), {tok.substr(eq + 1)}});
    } else {
      if (items.empty())
        throw ConfigError("--set '" + spec + "': '" + tok +
                          "' has no KEY= before it (expected e.g. Q5=2,R=1,1,1,1)");
      items.back().second.push_back(tok);
    }
  }
  if (items.empty()) throw ConfigError("--set: empty (expected e.g. Q5=2,R=1,1,1,1)");
  for (const auto& [key, values] : items) {
    const std::string field = "--set " + key;
    if (key == "integrator_on") {
      const std::string on = values.size() == 1 ? trim(values[0]) : "";
      if (on == "motor_position") {
        w.integrator = IntegratorOn::kMotorPosition;
      } else if (on == "link_position") {
        w.integrator = IntegratorOn::kLinkPosition;
      } else {
        throw ConfigError(field + ": expected motor_position or link_position, got '" +
                          join_values(values) + "'");
      }
      continue;
    }
    std::vector<double> v;
    for (const auto& s : values) v.push_back(parse_number(s, field));
    auto per_joint = [&](const std::string& what) {
      if (v.size() != 1 && v.size() != static_cast<std::size_t>(n))
        throw ConfigError(field + ": " + std::to_string(v.size()) + " values for " + what +
                          " (expected " + std::to_string(n) + ", one per joint, or 1 for all)");
      std::vector<double> out(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i)
        out[static_cast<std::size_t>(i)] = v.size() == 1 ? v[0] : v[static_cast<std::size_t>(i)];
      return out;
    };
    if (key.size() == 2 && (key[0] == 'Q' || key[0] == 'q') && key[1] >= '1' && key[1] <= '5') {
      const int block = key[1] - '1';  // original order [q; q̇; θ; θ̇; z], each n long
      const auto d = per_joint("the Q block");
      for (int i = 0; i < n; ++i)
        w.Q(block * n + i, block * n + i) = d[static_cast<std::size_t>(i)];
    } else if (key == "R" || key == "r") {
      const auto d = per_joint("R");
      for (int i = 0; i < n; ++i) w.R(i, i) = d[static_cast<std::size_t>(i)];
    } else if (key == "beta" || key == "delta") {
      if (v.size() != 1)
        throw ConfigError(field + ": " + std::to_string(v.size()) + " values (expected 1)");
      (key == "beta" ? w.beta : w.delta) = v[0];
    } else {
      throw ConfigError(field + ": unknown key '" + key +
                        "' (expected Q1..Q5, R, beta, delta or integrator_on)");
    }
  }
  validate_weights(w, n, "--set " + spec);
  return w;
}

bool DesignChoice::is_default() const {
  return method == Method::kLmi && h2_start == H2Start::kAuto && delay_samples == 0 &&
         !with_estimator && link_velocity;
}

std::string DesignChoice::describe() const {
  std::string s = to_string(method);
  if (h2_start != H2Start::kAuto) s += ", start " + to_string(h2_start);
  if (delay_samples != 0) s += ", " + std::to_string(delay_samples) + " samples of command delay";
  if (with_estimator) s += ", the velocity estimator";
  if (!link_velocity) s += ", Kd = 0";
  return s;
}

namespace {

/// The choice's options, without the estimator's coefficients (they need the robot).
DesignOptions options_of(const DesignChoice& c) {
  DesignOptions o;
  o.method = c.method;
  o.h2_start = c.h2_start;
  o.design_delay = c.delay_samples;
  o.link_velocity = c.link_velocity;
  return o;
}

}  // namespace

DesignOptions design_options_for(const plant::RobotModel& robot, const DesignChoice& c) {
  DesignOptions o = options_of(c);
  if (c.with_estimator) {
    const auto& sp = robot.sensors();
    const plant::ButterworthDifferentiator bw(
        sp.velocity_filter_order, sp.velocity_filter_cutoff_hz, robot.sample_period_s());
    o.estimator_b = bw.b();
    o.estimator_a = bw.a();
  }
  check_design_options(o);
  return o;
}

void check_design_choice(const DesignChoice& c) {
  DesignOptions o = options_of(c);
  if (c.with_estimator) o.estimator_b = {1.0};  // only whether there is one is checked
  check_design_options(o);
}

GainSet gain_set_for(const plant::RobotModel& robot, const std::string& robot_path,
                     const GainSource& src) {
  const int n = robot.num_joints();
  if (!src.gains_file.empty()) {
    if (!src.weights_file.empty() || !src.set.empty())
      throw ConfigError("--gains " + src.gains_file +
                        ": give either a gains file or weights (--weights/--set), not both");
    if (!src.design.is_default())
      throw ConfigError("--gains " + src.gains_file +
                        ": a gains file is not designed; give "
                        "either it or design options (" +
                        src.design.describe() + "), not both");
    GainSet g = load_gains_yaml(src.gains_file, n);
    if (std::abs(g.period_s - robot.sample_period_s()) > 1e-12 * robot.sample_period_s())
      throw ConfigError(src.gains_file + ": period_s = " + format_number(g.period_s) +
                        " but robot " + robot_path + " samples at " +
                        format_number(robot.sample_period_s()) + " s");
    return g;
  }
  const std::string wfile = src.weights_file.empty() ? robot_path : src.weights_file;
  DesignWeights w = load_design_weights(wfile, n);
  if (!src.set.empty()) w = apply_weight_overrides(w, src.set, n);
  const DesignOptions options = design_options_for(robot, src.design);
  const AugmentedModel model = augmented_model_for(robot, w);
  const Design d = design_gains(model, Structure::kDecentralized, options);
  GainSet g = gains_from_matrix(d.K);
  g.robot = robot.name();
  g.integrator_on = to_string(w.integrator);
  g.period_s = robot.sample_period_s();
  g.h2_cost = d.analysis.h2_cost;
  return g;
}

std::vector<double> flatten(const GainSet& set) {
  std::vector<double> k;
  for (const auto& j : set.joints) {
    const auto a = j.as_array();
    k.insert(k.end(), a.begin(), a.end());
  }
  return k;
}

}  // namespace jointnet::designer
