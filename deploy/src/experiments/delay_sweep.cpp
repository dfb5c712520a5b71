// `jointnet bench delay`: the injected-delay sweep with the predicted delay margin beside the
// measured one (see delay_sweep.hpp).
#include "jointnet/deploy/experiments/delay_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "jointnet/dds/impairment.hpp"
#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/analysis/metrics.hpp"
#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/deploy/experiments/run.hpp"
#include "jointnet/deploy/launcher/plot.hpp"
#include "jointnet/deploy/launcher/progress.hpp"
#include "jointnet/designer/delay.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/sensors.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json num(double x) { return std::isfinite(x) ? json(x) : json(); }

json times_1000(const json& x) { return x.is_number() ? json(x.get<double>() * 1e3) : json(); }

json metrics_json(const std::optional<StepMetrics>& m) {
  if (!m) return json();
  return {{"overshoot_pct", num(m->overshoot_pct)},
          {"settling_time_s", num(m->settling_time_s)},
          {"settled", m->settled},
          {"rise_time_s", num(m->rise_time_s)},
          {"steady_state_error_rad", num(m->steady_state_error_rad)},
          {"max_abs_u_v", num(m->max_abs_u_v)}};
}

std::optional<StepMetrics> try_step_metrics(const std::vector<double>& t,
                                            const std::vector<double>& y,
                                            const std::vector<double>& u, double t_step, double y0,
                                            double step) {
  try {
    for (double v : y)
      if (!std::isfinite(v)) return std::nullopt;
    return step_metrics(t, y, u, t_step, y0, step);
  } catch (const ConfigError&) {
    return std::nullopt;
  }
}

/// The linear model of the loop and its predicted margin, for every point of the sweep.
struct Prediction {
  plant::RobotModel robot;
  fs::path gains;            ///< the one gains file of every run
  designer::DelayLoop loop;  ///< the loop the prediction models
  std::string model;         ///< its description
  designer::DelayMargin margin;
  bool finite_margin = false;  ///< margin_samples in 0..999
  int brute_force = -1;        ///< the brute-force margin (-1 when not finite)
};

/// The gains (loaded or designed once, before any DDS thread: a design forks CSDP) and the loop
/// to predict: with the sensor models on, the agents see velocities from the plant's Butterworth
/// differentiator, whose phase lag near the crossover costs delay margin.
Prediction predict(const DelaySweepOptions& o) {
  Prediction p{plant::RobotModel::load(o.robot), o.out / "gains.yaml", {}, {}, {}, false, -1};
  const int n = p.robot.num_joints();
  const auto model =
      designer::augmented_model_for(p.robot, designer::load_design_weights(o.robot, n));
  designer::write_gains_yaml(p.gains,
                             designer::gain_set_for(p.robot, o.robot, {o.gains, "", "", o.design}));
  const Eigen::MatrixXd K = designer::gains_to_matrix(designer::load_gains_yaml(p.gains, n));
  const auto& sp = p.robot.sensors();
  if (!o.ideal_sensors && !sp.velocity_filter_ideal) {
    const plant::ButterworthDifferentiator bw(sp.velocity_filter_order,
                                              sp.velocity_filter_cutoff_hz, model.period_s);
    p.loop = designer::velocity_filter_loop(model, K, bw.b(), bw.a());
    p.model = "augmented model + the velocity estimator (Butterworth differentiator, order " +
              std::to_string(sp.velocity_filter_order) + ", " +
              std::to_string(sp.velocity_filter_cutoff_hz) + " Hz)";
  } else {
    p.loop = designer::ideal_sensor_loop(model, K);
    p.model = "augmented model, ideal sensors";
  }
  // The margin from the frequency response, checked by brute force.
  p.margin = designer::delay_margin(p.loop);
  p.finite_margin = p.margin.margin_samples >= 0 && p.margin.margin_samples < 1000;
  if (p.finite_margin)
    p.brute_force = designer::delay_margin_brute_force(p.loop, p.margin.margin_samples + 2);
  return p;
}

/// The predicted spectral radius over whole samples 0..max(the largest delay + 1, margin + 3).
json predicted_curve(const Prediction& p, double largest_delay_s) {
  const double T = p.loop.period_s;
  const int dmax = std::max(static_cast<int>(std::ceil(largest_delay_s / T)) + 1,
                            p.finite_margin ? p.margin.margin_samples + 3 : 0);
  json curve = json::array();
  for (int d = 0; d <= dmax; ++d)
    curve.push_back(
        {{"delay_samples", d}, {"spectral_radius", designer::delayed_spectral_radius(p.loop, d)}});
  return curve;
}

/// The prediction of the linear model at `d` samples of loop delay, with the mean RMS error.
json predict_point(const designer::DelayLoop& model, int d, double amplitude, double window_s) {
  const int n = model.num_joints;
  const double T = model.period_s;
  const int ticks = static_cast<int>(std::llround(window_s / T));
  const double rho = designer::delayed_spectral_radius(model, d);
  json p{{"delay_samples", d}, {"spectral_radius", rho}, {"stable", rho < 1.0}};
  const auto resp = designer::delayed_step_response(
      model, d, std::vector<double>(static_cast<std::size_t>(n), amplitude), ticks);
  json joints = json::array();
  double rms_sum = 0.0;
  const int every_10ms = std::max(1, static_cast<int>(std::llround(0.01 / T)));
  for (int i = 0; i < n; ++i) {
    std::vector<double> y(static_cast<std::size_t>(ticks)), u(y.size()), r(y.size(), amplitude);
    for (int k = 0; k < ticks; ++k) {
      y[static_cast<std::size_t>(k)] = resp.q(k, i);
      u[static_cast<std::size_t>(k)] = resp.u(k, i);
    }
    // An unstable prediction diverges: no RMS (null), the curve is kept for the plot.
    const double e = rho < 1.0 ? rms_error(resp.t_s, r, y, 0.0) : kNaN;
    rms_sum += e;
    json q10 = json::array();
    for (int k = 0; k < ticks; k += every_10ms) q10.push_back(num(y[static_cast<std::size_t>(k)]));
    joints.push_back(
        {{"joint", i + 1},
         {"step",
          rho < 1.0 ? metrics_json(try_step_metrics(resp.t_s, y, u, 0.0, 0.0, amplitude)) : json()},
         {"rms_error_rad", num(e)},
         {"q_every_10ms", q10}});
  }
  p["joints"] = joints;
  p["rms_error_rad_mean"] = num(rms_sum / n);
  return p;
}

/// The shim on the plant's command readers for injected delay `D` (s).
dds::ImpairmentSpec impairment_for(const DelaySweepOptions& o, double D) {
  dds::ImpairmentSpec spec;
  spec.delay_ns = static_cast<std::int64_t>(std::llround(D * 1e9));
  spec.jitter_ns = static_cast<std::int64_t>(std::llround(o.jitter_s * 1e9));
  spec.loss = o.loss;
  spec.seed = o.seed;
  spec.topic = "command";
  return spec;
}

RunOptions point_run(const DelaySweepOptions& o, const Prediction& p, double D) {
  RunOptions ro;
  ro.launch.robot = o.robot;
  ro.launch.mode = "realtime";
  ro.launch.ideal_sensors = o.ideal_sensors;
  ro.launch.nodes.domain = o.domain;
  ro.launch.nodes.realtime.rt_priority = o.rt_priority;
  if (const auto spec = impairment_for(o, D); spec.active())
    ro.launch.impair_plant = dds::describe(spec);
  ro.experiment = "step";
  ro.duration_s = o.duration_s;
  ro.amplitude_rad = o.amplitude_rad;
  ro.gains = p.gains.string();
  ro.out = o.out / ("delay_" + delay_label(D));
  ro.no_plots = true;
  ro.quiet = true;
  ro.print_summary = false;
  return ro;
}

/// The effective delay (s) of a trace: where the commands of the step window took effect.
std::vector<double> apply_offsets(const Trace& tr, double t_step) {
  std::vector<double> offsets;
  if (!tr.has_latency()) return offsets;
  for (std::size_t k = 0; k < tr.rows; ++k)
    for (int i = 0; i < tr.num_joints; ++i) {
      const double off = tr.apply_offset_s(static_cast<Eigen::Index>(k), i);
      if (tr.time_s[k] >= t_step && std::isfinite(off)) offsets.push_back(off);
    }
  return offsets;
}

/// Per joint: the step metrics (when stable) and the RMS error after the step in deviations from
/// the pre-step equilibrium (with the integrator on the motor position the link rests off r by
/// the spring deflection before the step).
json joints_measured(const Trace& tr, const std::vector<double>& t, double t_step, double amp,
                     bool stable, double& rms_mean) {
  const std::size_t rows = tr.rows;
  const auto k_step = static_cast<std::size_t>(std::llround(t_step / tr.period_s));
  json mj = json::array();
  double rms_sum = 0.0;
  for (int i = 0; i < tr.num_joints; ++i) {
    std::vector<double> q(rows), uu = column_filled(tr.u, i, rows),
                                 rr = column_filled(tr.reference, i, rows);
    for (std::size_t k = 0; k < rows; ++k) q[k] = tr.q(k, i);
    const double y0 = q[std::min(k_step, rows - 1)];
    const double r0 = rr[k_step > 0 ? std::min(k_step, rows) - 1 : 0];
    std::vector<double> rd(rows), qd(rows);
    for (std::size_t k = 0; k < rows; ++k) {
      rd[k] = rr[k] - r0;
      qd[k] = q[k] - y0;
    }
    double e = kNaN;
    try {
      e = rms_error(t, rd, qd, t_step);
    } catch (const ConfigError&) {
    }
    rms_sum += e;
    mj.push_back(
        {{"joint", i + 1},
         {"step", stable ? metrics_json(try_step_metrics(t, q, uu, t_step, y0, amp)) : json()},
         {"rms_error_rad", num(e)}});
  }
  rms_mean = rms_sum / tr.num_joints;
  return mj;
}

/// One point: the run, what it measured and the prediction at its effective delay.
json sweep_point(const DelaySweepOptions& o, const Prediction& p, double D, Interruption& stop) {
  const RunOptions ro = point_run(o, p, D);
  json pt{{"injected_delay_s", D},
          {"injected_delay_ms", D * 1e3},
          {"impairment", dds::describe(impairment_for(o, D))},
          {"run_dir", ro.out.string()}};
  RunOutcome r;
  try {
    r = run_experiment(ro, &stop);
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    pt["error"] = e.what();
    pt["measured"] = {{"stable", false}, {"reason", std::string("run failed: ") + e.what()}};
    return pt;
  }
  const PhaseResult& ph = r.results.at(0);
  const Eigen::VectorXd vmax = p.robot.voltage_limit();
  json measured =
      measure_step_run(ph.trace, std::vector<double>(vmax.data(), vmax.data() + vmax.size()),
                       kSettleS, o.amplitude_rad);
  for (const char* key :
       {"missed_commands", "late_commands_applied", "stale_commands", "impairment", "latency_us"})
    if (ph.plant_summary.contains(key)) measured[key] = ph.plant_summary[key];
  measured["trace"] = (ro.out / "trace.csv").string();
  // The prediction at the nearest whole number of samples of the effective delay.
  const double T = p.loop.period_s;
  const double eff =
      measured["effective_delay_s"].is_number() ? measured["effective_delay_s"].get<double>() : D;
  pt["measured"] = measured;
  pt["predicted"] = predict_point(p.loop, static_cast<int>(std::llround(eff / T)), o.amplitude_rad,
                                  o.duration_s - kSettleS);
  return pt;
}

/// A number with 4 significant digits ("nan" when missing), for the progress line.
std::string g4(const json& x) { return format_number(x.is_number() ? x.get<double>() : kNaN, 4); }

std::string point_progress(const json& pt) {
  const json& m = pt["measured"];
  if (pt.contains("error")) return "run FAILED: " + pt["error"].get<std::string>();
  const json& pr = pt["predicted"];
  return "effective " + g4(times_1000(m["effective_delay_s"])) + " ms, measured " +
         (m["stable"].get<bool>() ? std::string("stable")
                                  : "UNSTABLE (" + m["reason"].get<std::string>() + ")") +
         ", predicted (d = " + std::to_string(pr["delay_samples"].get<int>()) + ", radius " +
         g4(pr["spectral_radius"]) + ") " + (pr["stable"].get<bool>() ? "stable" : "UNSTABLE") +
         "; RMS error " + g4(m["rms_error_rad_mean"]) + " rad measured, " +
         g4(pr["rms_error_rad_mean"]) + " predicted";
}

json predicted_margin_json(const Prediction& p) {
  const auto& m = p.margin;
  return {{"margin_samples", m.margin_samples},
          {"margin_s", num(m.margin_s)},
          {"critical_delay_samples", num(m.critical_delay_samples)},
          {"critical_delay_s", num(m.critical_delay_s)},
          {"crossover_hz", num(m.crossover_hz)},
          {"phase_margin_deg", num(m.phase_margin_deg)},
          {"brute_force_margin_samples", p.brute_force},
          {"model", p.model},
          {"method", "frequency response: eigenvalues of K (zI - A)^-1 B on the unit circle"}};
}

json sweep_json(const DelaySweepOptions& o, const Prediction& p, json curve, json points) {
  const double T = p.loop.period_s;
  json s;
  s["robot"] = p.robot.name();
  s["period_s"] = T;
  s["gains"] = p.gains.string();
  s["amplitude_rad"] = o.amplitude_rad;
  s["duration_s"] = o.duration_s;
  s["jitter_s"] = o.jitter_s;
  s["loss"] = o.loss;
  s["seed"] = o.seed;
  s["rt_priority"] = o.rt_priority;
  s["ideal_sensors"] = o.ideal_sensors;
  s["stability_rule"] =
      "unstable if non-finite, |u| >= 0.98 Vmax in the last second, or RMS(du) last second > " +
      std::to_string(kGrowthUnstable) + " x RMS(du) over [step+0.5, step+1.5] s";
  s["predicted_margin"] = predicted_margin_json(p);
  s["predicted_radius_by_delay"] = std::move(curve);
  s["measured_margin"] = measured_margin(points, T, p.margin.margin_samples, p.finite_margin);
  s["points"] = std::move(points);
  return s;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw ConfigError(path.string() + ": write failed");
}

}  // namespace

void validate(const DelaySweepOptions& o) {
  if (o.delays_s.empty()) throw ConfigError("--delays: no delay given");
  designer::check_design_choice(o.design);
  for (double d : o.delays_s)
    if (!(d >= 0.0) || !std::isfinite(d))
      throw ConfigError("--delays: " + format_number(d) + " s must be >= 0");
  if (!(o.duration_s >= kSettleS + 3.0) || !std::isfinite(o.duration_s))
    throw ConfigError("--duration " + format_number(o.duration_s) +
                      ": expected >= " + format_number(kSettleS + 3.0) +
                      " s (2 s settle + at least 3 s after the step)");
  if (!(o.jitter_s >= 0.0) || !(o.loss >= 0.0 && o.loss <= 1.0))
    throw ConfigError("--jitter must be >= 0 and --loss within 0..100 %");
}

std::vector<double> sweep_delays(std::vector<double> delays, bool refine, int margin, double T) {
  if (refine && margin >= 0 && margin < 1000)
    for (int m = std::max(0, margin - 1); m <= margin + 2; ++m) delays.push_back(m * T);
  std::sort(delays.begin(), delays.end());
  delays.erase(std::unique(delays.begin(), delays.end(),
                           [](double a, double b) { return std::abs(a - b) < 1e-9; }),
               delays.end());
  return delays;
}

json measure_step_run(const Trace& tr, const std::vector<double>& vmax, double t_step,
                      double amplitude_rad) {
  const std::size_t rows = tr.rows;
  const std::vector<double> t(tr.time_s.begin(), tr.time_s.begin() + static_cast<long>(rows));
  const std::vector<double> offsets = apply_offsets(tr, t_step);
  const double eff = offsets.empty() ? kNaN : percentile(offsets, 50);
  json m{{"effective_delay_s", num(eff)},
         {"effective_delay_samples", num(eff / tr.period_s)},
         {"effective_delay_p10_s", offsets.empty() ? json() : num(percentile(offsets, 10))},
         {"effective_delay_p90_s", offsets.empty() ? json() : num(percentile(offsets, 90))},
         {"commands_applied", offsets.size()}};
  TickMatrix u(static_cast<Eigen::Index>(rows), tr.num_joints);
  for (int i = 0; i < tr.num_joints; ++i) {
    const auto ui = column_filled(tr.u, i, rows);
    for (std::size_t k = 0; k < rows; ++k) u(static_cast<Eigen::Index>(k), i) = ui[k];
  }
  const StabilityVerdict v = judge_stability(t, u, vmax, t_step);
  m["stable"] = v.stable;
  m["growth"] = num(v.growth);
  m["saturated_at_end"] = v.saturated_at_end;
  m["reason"] = v.reason;
  double rms_mean = kNaN;
  m["joints"] = joints_measured(tr, t, t_step, amplitude_rad, v.stable, rms_mean);
  m["rms_error_rad_mean"] = num(rms_mean);
  return m;
}

json measured_margin(const json& points, double T, int predicted, bool finite_margin) {
  std::vector<std::pair<double, bool>> by_effective;
  for (const auto& pt : points) {
    const auto& m = pt["measured"];
    const double eff = m.contains("effective_delay_s") && m["effective_delay_s"].is_number()
                           ? m["effective_delay_s"].get<double>()
                           : pt["injected_delay_s"].get<double>();
    by_effective.emplace_back(eff, m["stable"].get<bool>());
  }
  std::sort(by_effective.begin(), by_effective.end());
  double last_stable = -1.0, first_unstable = std::numeric_limits<double>::infinity();
  for (const auto& [eff, stable] : by_effective) {
    if (!stable) {
      first_unstable = eff;
      break;
    }
    last_stable = eff;
  }
  const int margin = last_stable >= 0 ? static_cast<int>(std::floor(last_stable / T + 1e-9)) : -1;
  const bool within = finite_margin && std::isfinite(first_unstable) &&
                      std::abs(margin - predicted) <= 1 &&
                      first_unstable / T <= predicted + 2 + 1e-9;
  return {{"last_stable_effective_delay_s", last_stable >= 0 ? num(last_stable) : json()},
          {"first_unstable_effective_delay_s", num(first_unstable)},
          {"last_stable_effective_delay_samples", last_stable >= 0 ? num(last_stable / T) : json()},
          {"first_unstable_effective_delay_samples", num(first_unstable / T)},
          {"margin_samples", margin},
          {"within_one_sample_of_predicted", within}};
}

std::string delay_label(double s) { return format_number(s * 1e3, 6) + "ms"; }

DelaySweepResult run_delay_sweep(const DelaySweepOptions& o) {
  validate(o);
  fs::create_directories(o.out);
  const Progress progress(o.quiet);
  const Prediction p = predict(o);
  const auto& m = p.margin;
  progress.line("predicted delay margin " + std::to_string(m.margin_samples) + " samples (" +
                format_number(m.margin_s * 1e3, 6) + " ms; critical delay " +
                format_number(m.critical_delay_samples, 6) + " samples at " +
                format_number(m.crossover_hz, 6) + " Hz, phase margin " +
                format_number(m.phase_margin_deg, 6) + " deg); brute force " +
                std::to_string(p.brute_force) + " samples");
  const std::vector<double> delays =
      sweep_delays(o.delays_s, o.refine, m.margin_samples, p.loop.period_s);
  Interruption stop;  // after the design (a fork), before any DDS thread
  json points = json::array();
  for (std::size_t i = 0; i < delays.size(); ++i) {
    progress.print("delay " + delay_label(delays[i]) + " (" + std::to_string(i + 1) + "/" +
                   std::to_string(delays.size()) + "): ");
    points.push_back(sweep_point(o, p, delays[i], stop));
    progress.line(point_progress(points.back()));
    stop.check();
  }
  DelaySweepResult result;
  result.sweep = sweep_json(o, p, predicted_curve(p, delays.back()), std::move(points));
  result.json_path = o.out / "delay_sweep.json";
  result.markdown_path = o.out / "delay_sweep.md";
  write_text(result.json_path, result.sweep.dump(2) + "\n");
  write_text(result.markdown_path, delay_sweep_markdown(result.sweep));
  if (o.plots) {
    const PlotRun plot =
        run_plot_script("plot_delay.py", {o.out.string()}, o.out / "plot_delay.log");
    if (plot.ok)
      result.plot_path = o.out / "delay_sweep.png";
    else
      progress.warn(plot.warning);
  }
  return result;
}

std::vector<double> parse_delay_list(const std::string& text, const std::string& option) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) throw ConfigError(option + " '" + text + "': empty item");
    items.push_back(item);
  }
  if (items.empty()) throw ConfigError(option + " '" + text + "': no delay given");
  const auto split = [&](const std::string& it, double& x) {
    char* end = nullptr;
    x = std::strtod(it.c_str(), &end);
    if (end == it.c_str() || !std::isfinite(x))
      throw ConfigError(option + " item '" + it + "': expected a finite number");
    return std::string(end);
  };
  double x = 0.0;
  const std::string last_unit = split(items.back(), x);
  const auto scale_of = [&](const std::string& unit, const std::string& it) {
    if (unit == "ns") return 1e-9;
    if (unit == "us") return 1e-6;
    if (unit == "ms") return 1e-3;
    if (unit == "s") return 1.0;
    throw ConfigError(
        option + " item '" + it + "': " +
        (unit.empty()
             ? std::string("no unit (put ns, us, ms or s on the last item, e.g. 0,1,2,5ms)")
             : "unknown unit '" + unit + "' (expected ns, us, ms or s)"));
  };
  if (!last_unit.empty()) scale_of(last_unit, items.back());  // a bad unit is named where it is
  std::vector<double> out;
  for (const auto& it : items) {
    const std::string unit = split(it, x);
    const double s = x * scale_of(unit.empty() ? last_unit : unit, it);
    if (s < 0.0) throw ConfigError(option + " item '" + it + "': must be >= 0");
    out.push_back(s);
  }
  return out;
}

namespace {

const std::string kDash = "—";

std::string fx(const json& x, int decimals) { return format_fixed(x, decimals, 1.0, kDash); }

/// The mean over the joints of step figure `key`, or null if a joint has none.
json mean_of(const json& joints, const char* key) {
  if (!joints.is_array()) return json();
  double sum = 0;
  int c = 0;
  for (const auto& j : joints) {
    if (!j["step"].is_object() || !j["step"][key].is_number()) return json();
    sum += j["step"][key].get<double>();
    ++c;
  }
  return c ? json(sum / c) : json();
}

void markdown_head(std::ostream& md, const json& s) {
  md << std::fixed;
  const auto& pm = s["predicted_margin"];
  const auto& mm = s["measured_margin"];
  md << "# Delay sweep (" << s["robot"].get<std::string>()
     << ", T = " << s["period_s"].get<double>() * 1e3 << " ms, step " << fx(s["amplitude_rad"], 4)
     << " rad on every joint, "
     << (s.value("ideal_sensors", false) ? "ideal sensors" : "sensor models on") << ")\n\n";
  md << "Model: " << pm.value("model", std::string("?")) << ".  \n";
  md << "Predicted delay margin: **" << pm["margin_samples"] << " samples** (critical delay "
     << fx(pm["critical_delay_samples"], 2) << " samples at " << fx(pm["crossover_hz"], 2)
     << " Hz, phase margin " << fx(pm["phase_margin_deg"], 1) << "°; brute force "
     << pm["brute_force_margin_samples"] << " samples).  \n";
  md << "Measured: every point stable up to an effective delay of "
     << fx(mm["last_stable_effective_delay_samples"], 2) << " samples, unstable from "
     << fx(mm["first_unstable_effective_delay_samples"], 2) << " samples: measured margin **"
     << mm["margin_samples"] << " samples** (floor of the last stable "
     << "effective delay; the true one lies in that bracket); within one sample of the prediction "
        "(and "
     << "the bracket closed within one sample above it): **"
     << (mm["within_one_sample_of_predicted"].get<bool>() ? "yes" : "no") << "**.\n\n";
  md << "Effective delay = median of where each command took effect after the start of the tick it "
        "answers (injected + the loop's own latency); the prediction is at its nearest whole "
        "sample. "
     << s["stability_rule"].get<std::string>()
     << ". Overshoot and settling are the mean over the joints "
        "(\"—\" when unstable); RMS error of r − q after the step in deviations from the pre-step "
        "equilibrium (as the linear model), mean over the joints.\n\n";
}

void markdown_row(std::ostream& md, const json& p) {
  const auto& m = p["measured"];
  const json pr = p.contains("predicted") ? p["predicted"] : json::object();
  const json mjs = m.contains("joints") ? m["joints"] : json();
  const json pjs = pr.contains("joints") ? pr["joints"] : json();
  const auto stable = [](bool b) { return b ? std::string("stable") : "**unstable**"; };
  md << "| " << fx(p["injected_delay_ms"], 1) << " | "
     << (m.contains("effective_delay_s") ? fx(times_1000(m["effective_delay_s"]), 3) : kDash)
     << " | " << stable(m["stable"].get<bool>()) << " | "
     << (m.contains("growth") ? fx(m["growth"], 2) : kDash) << " | "
     << (pr.contains("delay_samples") ? std::to_string(pr["delay_samples"].get<int>()) : kDash)
     << " | " << (pr.contains("spectral_radius") ? fx(pr["spectral_radius"], 5) : kDash) << " | "
     << (pr.contains("stable") ? stable(pr["stable"].get<bool>()) : kDash) << " | "
     << fx(mean_of(mjs, "overshoot_pct"), 1) << " / " << fx(mean_of(pjs, "overshoot_pct"), 1)
     << " | " << fx(mean_of(mjs, "settling_time_s"), 2) << " / "
     << fx(mean_of(pjs, "settling_time_s"), 2) << " | "
     << fx(m.contains("rms_error_rad_mean") ? times_1000(m["rms_error_rad_mean"]) : json(), 2)
     << " / "
     << fx(pr.contains("rms_error_rad_mean") ? times_1000(pr["rms_error_rad_mean"]) : json(), 2)
     << " |\n";
}

}  // namespace

std::string delay_sweep_markdown(const json& s) {
  std::ostringstream md;
  markdown_head(md, s);
  md << "| injected (ms) | effective (ms) | measured | growth | pred. d | pred. radius | predicted "
        "| "
        "overshoot % meas / pred | settling s meas / pred | RMS error mrad meas / pred |\n";
  md << "|---:|---:|---|---:|---:|---:|---|---|---|---|\n";
  for (const auto& p : s["points"]) markdown_row(md, p);
  return md.str();
}

}  // namespace jointnet::deploy
