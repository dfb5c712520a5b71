// `jointnet design` (see design_study.hpp).
#include "jointnet/deploy/experiments/design_study.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <sstream>

#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/sensors.hpp"

namespace jointnet::deploy {
namespace {

namespace jd = jointnet::designer;
using json = nlohmann::json;

std::string diag_string(const Eigen::MatrixXd& m) {
  std::ostringstream os;
  os << "diag{";
  for (Eigen::Index i = 0; i < m.rows(); ++i) os << (i ? ", " : "") << m(i, i);
  os << "}";
  return os.str();
}

json nullable(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

bool block_diagonal(const Eigen::MatrixXd& K, int n) {
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 5 * n; ++c)
      if (c / 5 != i && K(i, c) != 0.0) return false;
  return true;
}

std::vector<DelayMarginReport> delay_margins(const plant::RobotModel& robot,
                                             const jd::AugmentedModel& model,
                                             const Eigen::MatrixXd& K) {
  const auto& sp = robot.sensors();
  const plant::ButterworthDifferentiator bw(sp.velocity_filter_order, sp.velocity_filter_cutoff_hz,
                                            model.period_s);
  const std::pair<const char*, jd::DelayLoop> loops[] = {
      {"ideal_sensors", jd::ideal_sensor_loop(model, K)},
      {"velocity_estimator", jd::velocity_filter_loop(model, K, bw.b(), bw.a())}};
  std::vector<DelayMarginReport> out;
  for (const auto& [name, loop] : loops) {
    DelayMarginReport r{name, jd::delay_margin(loop), -2};
    if (r.margin.margin_samples >= 0 && r.margin.margin_samples < 1000)
      r.brute_force = jd::delay_margin_brute_force(loop, r.margin.margin_samples + 1);
    out.push_back(r);
  }
  return out;
}

void print_h2(std::ostream& out, const DesignStudy& s) {
  const auto& d = s.design;
  if (!d.h2) return;
  const auto& r = *d.h2;
  out << "structured-H2 (true H2 cost over per-joint gains, BFGS + Wolfe line search inside the "
         "delta-disc): "
      << "start " << d.start << (d.start_note.empty() ? "" : " (" + d.start_note + ")") << ", J "
      << std::setprecision(7) << r.start_cost << " -> " << r.cost << ", " << r.iterations
      << " iterations, " << r.evaluations << " evaluations, " << r.rejected_outside_disc
      << " steps refused outside the disc, stop: " << jd::to_string(r.stop) << " ("
      << std::setprecision(3) << r.relative_gradient << "), " << std::fixed << std::setprecision(1)
      << r.solve_ms << " ms" << std::defaultfloat << std::setprecision(6) << "\n";
  if (s.design_delay > 0 || s.with_estimator)
    out << "designed for: " << s.design_delay << " samples of command delay"
        << (s.with_estimator ? ", the velocity estimator in the loop" : ", ideal sensors")
        << "; the cost minimized (that loop's H2 cost) " << d.designed_loop_cost
        << "; below: the analysis of the gain without delay and with ideal sensors\n";
}

void print_solver(std::ostream& out, const DesignStudy& s) {
  const auto& d = s.design;
  print_h2(out, s);
  if (!d.lmi) {
    if (d.h2) return;
    out << s.solver_status << ", " << std::fixed << std::setprecision(1) << s.solve_ms << " ms"
        << std::defaultfloat << "\n";
    return;
  }
  const auto& info = d.lmi->info;
  out << "LMI (eqs. 14, 19, 20): " << info.decision_variables << " decision variables";
  if (s.structure == jd::Structure::kDecentralized) {
    const int n = s.num_joints;
    out << " (P " << 15 * n << ", Y " << 5 * n << ", X " << n * (n + 1) / 2 << ")";
  }
  out << "\nCSDP: " << info.solver_status << " (code " << info.solver_code << "), "
      << info.iterations << " iterations" << (info.attempts > 1 ? " in 2 attempts" : "") << ", "
      << std::fixed << std::setprecision(1) << info.solve_ms << " ms" << std::defaultfloat << "\n";
  out << std::setprecision(3)
      << "verification: min eig/norm of LMI (14) = " << info.lmi14_min_eig_rel << " (solver form "
      << info.scaled_lmi14_min_eig_rel << "), of LMI (19) = " << info.lmi19_min_eig_rel
      << "; spectral radius " << std::setprecision(8) << info.spectral_radius << " < delta"
      << std::setprecision(6) << "\n";
}

void print_gains(std::ostream& out, const DesignStudy& s) {
  const int n = s.num_joints;
  const auto& K = s.design.K;
  out << "\ngains (u_i = -K_i x_i, x_i = [q_i, qd_i, theta_i, thetad_i, z_i]; V/rad, V s/rad, "
         "V/(rad sample)):\n";
  if (s.decentralized_gain) {
    out << "  joint          Kp          Kd         Kpm         Kdm          Kz\n";
    for (int i = 0; i < n; ++i) {
      out << "  " << std::setw(5) << i + 1;
      for (int c = 0; c < 5; ++c)
        out << std::setw(12) << std::fixed << std::setprecision(4) << K(i, 5 * i + c);
      out << std::defaultfloat << "\n";
    }
    return;
  }
  out << "  K (" << n << "x" << 5 * n << ", per-joint state order):\n";
  for (int i = 0; i < n; ++i) {
    out << "  ";
    for (int c = 0; c < 5 * n; ++c) out << std::setw(11) << std::setprecision(4) << K(i, c);
    out << "\n";
  }
}

void print_analysis(std::ostream& out, const DesignStudy& s) {
  const auto& a = s.design.analysis;
  out << std::setprecision(6);
  if (s.design.lmi) out << "\nLMI objective tr(QP) + tr(X): " << s.design.lmi->objective << "\n";
  out << "H2 cost tr(Q P) + tr(R K P K^T), P = (A-BK) P (A-BK)^T + beta I: " << a.h2_cost
      << "\ncentralized LQR (DARE) H2 cost: " << a.lqr_h2_cost
      << "\nratio (price of decentralization): " << a.cost_ratio << "\n";
  out << "\nclosed loop: spectral radius " << std::setprecision(8) << a.spectral_radius
      << std::setprecision(6) << "; modes (s = ln z / T):\n";
  out << "      f (Hz)     damping        |z|\n";
  for (const auto& m : a.modes)
    out << "  " << std::setw(10) << std::setprecision(4) << m.frequency_hz << "  " << std::setw(10)
        << m.damping << "  " << std::setw(10) << std::setprecision(7) << std::abs(m.z) << "\n";
  out << std::setprecision(4) << "-3 dB bandwidth, reference r_i -> link position q_i:";
  for (int i = 0; i < s.num_joints; ++i)
    out << "  joint " << i + 1 << ": " << a.bandwidth_hz(i) << " Hz";
  out << std::setprecision(6) << "\n";
}

void print_margins(std::ostream& out, const DesignStudy& s) {
  if (s.margins.empty()) return;
  out << "\ndelay margin (largest loop delay that keeps the loop stable):\n";
  for (const auto& r : s.margins) {
    const auto& m = r.margin;
    out << "  " << std::setw(18) << std::left << r.loop << std::right << ": " << m.margin_samples
        << " samples (" << m.margin_s * 1e3 << " ms); critical delay " << std::setprecision(4)
        << m.critical_delay_samples << " samples at " << m.crossover_hz << " Hz, phase margin "
        << m.phase_margin_deg << " deg; brute force " << r.brute_force << std::setprecision(6)
        << "\n";
  }
}

void print_row(std::ostream& out, const std::string& label, const DesignStudy& s,
               const std::function<std::string(const ComparedGain&)>& cell) {
  out << "  " << std::setw(30) << std::left << label << std::right;
  for (const auto& g : s.comparison) out << std::setw(24) << cell(g);
  out << "\n";
}

std::string num(double v, int precision) {
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}

std::string margin_cell(const ComparedGain& g, std::size_t i) {
  if (i >= g.margins.size()) return "-";
  const auto& m = g.margins[i].margin;
  return std::to_string(m.margin_samples) + " (d* " + num(m.critical_delay_samples, 4) + ")";
}

void print_comparison(std::ostream& out, const DesignStudy& s) {
  if (s.comparison.empty()) return;
  out << "\nside by side (the same Q, R, beta, delta; H2 cost as above):\n";
  print_row(out, "", s, [](const ComparedGain& g) { return g.name; });
  print_row(out, "H2 cost", s, [](const ComparedGain& g) { return num(g.analysis.h2_cost, 7); });
  print_row(out, "ratio to LQR", s,
            [](const ComparedGain& g) { return num(g.analysis.cost_ratio, 5); });
  print_row(out, "spectral radius", s,
            [](const ComparedGain& g) { return num(g.analysis.spectral_radius, 8); });
  for (int k = 0; k < 3; ++k)
    print_row(out, "slowest mode " + std::to_string(k + 1) + " tau s (Hz, zeta)", s,
              [&](const ComparedGain& g) {
                const auto m = slowest_modes(g.analysis, s.model.period_s, 3);
                if (k >= static_cast<int>(m.size())) return std::string("-");
                return num(m[k].time_constant_s, 3) + " (" + num(m[k].frequency_hz, 3) + ", " +
                       num(m[k].damping, 2) + ")";
              });
  for (int i = 0; i < s.num_joints; ++i)
    print_row(out, "bandwidth joint " + std::to_string(i + 1) + " (Hz)", s,
              [i](const ComparedGain& g) { return num(g.analysis.bandwidth_hz(i), 4); });
  print_row(out, "delay margin, ideal (samples)", s,
            [](const ComparedGain& g) { return margin_cell(g, 0); });
  print_row(out, "delay margin, estimator", s,
            [](const ComparedGain& g) { return margin_cell(g, 1); });
  print_row(out, "design time (ms)", s, [](const ComparedGain& g) { return num(g.design_ms, 4); });
}

/// The three gains side by side: the LMI's and the structured-H2's (from one structured-H2
/// design, whose start is the LMI gain) and the LQR.
std::vector<ComparedGain> compare_gains(const plant::RobotModel& robot, const DesignStudy& s,
                                        const jd::LmiOptions& lmi) {
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  o.lmi = lmi;
  const jd::Design h2 =
      s.design.h2 ? s.design : jd::design_gains(s.model, jd::Structure::kDecentralized, o);
  std::vector<ComparedGain> out;
  if (h2.lmi) out.push_back({"lmi", h2.lmi->K, {}, {}, h2.lmi->info.solve_ms});
  out.push_back({"structured-h2", h2.K, {}, {}, h2.h2->solve_ms});
  out.push_back({"lqr", h2.lqr.K, {}, {}, h2.lqr_solve_ms});
  for (auto& g : out) {
    g.analysis = jd::analyze(s.model, g.K, h2.lqr.K);
    g.margins = delay_margins(robot, s.model, g.K);
  }
  return out;
}

}  // namespace

std::vector<SlowMode> slowest_modes(const jd::DesignAnalysis& a, double period_s, int count) {
  std::vector<SlowMode> m;
  for (const auto& mode : a.modes) {
    const double r = std::abs(mode.z);
    if (!(r > 0.0)) continue;
    m.push_back({-period_s / std::log(r), mode.frequency_hz, mode.damping});
  }
  std::sort(m.begin(), m.end(), [](const SlowMode& x, const SlowMode& y) {
    return x.time_constant_s > y.time_constant_s;
  });
  if (static_cast<int>(m.size()) > count) m.resize(static_cast<std::size_t>(count));
  return m;
}

DesignStudy run_design_study(const DesignStudyOptions& o) {
  DesignStudy s;
  s.structure = jd::parse_structure(o.structure);
  const auto robot = plant::RobotModel::load(o.robot);
  s.robot = robot.name();
  s.num_joints = robot.num_joints();
  s.weights = jd::load_design_weights(o.robot, s.num_joints);
  s.model = jd::augmented_model_for(robot, s.weights);
  jd::DesignOptions options = jd::design_options_for(robot, o.design);
  options.lmi.accept_reduced_accuracy = o.accept_near_optimal;
  s.design = jd::design_gains(s.model, s.structure, options);
  s.decentralized_gain = block_diagonal(s.design.K, s.num_joints);
  if (s.design.h2) {
    s.decision_variables =
        static_cast<int>(jd::structured_h2_problem(s.model, options.link_velocity).mask.sum());
    s.solve_ms = s.design.h2->solve_ms;
    s.solver_status = "structured-h2: " + jd::to_string(s.design.h2->stop);
  } else if (s.design.lmi) {
    s.decision_variables = s.design.lmi->info.decision_variables;
    s.solve_ms = s.design.lmi->info.solve_ms;
    s.solver_status = s.design.lmi->info.solver_status;
  } else {
    const auto& q = s.design.lqr;
    std::ostringstream os;
    os << "DARE solved (doubling " << q.doubling_steps << " steps, Newton " << q.newton_steps
       << " steps, relative residual " << q.relative_residual << ")";
    s.solver_status = os.str();
    s.solve_ms = s.design.lqr_solve_ms;
  }
  s.design_delay = o.design.delay_samples;
  s.with_estimator = o.design.with_estimator;
  if (o.delay_margin) s.margins = delay_margins(robot, s.model, s.design.K);
  if (o.compare) {
    if (s.structure != jd::Structure::kDecentralized)
      throw ConfigError("--compare compares decentralized designs; --structure " + o.structure +
                        " is not one (leave --structure at decentralized)");
    s.comparison = compare_gains(robot, s, options.lmi);
  }
  return s;
}

void print_design_study(std::ostream& out, const DesignStudy& s) {
  const auto& m = s.model;
  out << "jointnet design: robot " << s.robot << " (" << s.num_joints
      << " joints), T = " << m.period_s * 1e3 << " ms, structure " << jd::to_string(s.structure)
      << ", method " << jd::to_string(s.design.method) << "\n";
  out << "weights (original order [q; qd; theta; thetad; z]): Q = " << diag_string(s.weights.Q)
      << ", R = " << diag_string(s.weights.R) << ", beta = " << m.beta << ", delta = " << m.delta
      << ", integrator on " << jd::to_string(m.integrator) << "\n";
  print_solver(out, s);
  print_gains(out, s);
  print_analysis(out, s);
  print_margins(out, s);
  print_comparison(out, s);
}

json design_json(const DesignStudy& s) {
  const int n = s.num_joints;
  const auto& d = s.design;
  const auto& a = d.analysis;
  json j;
  for (const auto& r : s.margins)
    j["delay_margin"][r.loop] = {{"margin_samples", r.margin.margin_samples},
                                 {"margin_s", r.margin.margin_s},
                                 {"critical_delay_samples", r.margin.critical_delay_samples},
                                 {"crossover_hz", r.margin.crossover_hz},
                                 {"phase_margin_deg", r.margin.phase_margin_deg},
                                 {"brute_force_margin_samples", r.brute_force}};
  j["robot"] = s.robot;
  j["period_s"] = s.model.period_s;
  j["structure"] = jd::to_string(s.structure);
  j["method"] = jd::to_string(d.method);
  j["design_delay_samples"] = s.design_delay;
  j["design_with_estimator"] = s.with_estimator;
  j["designed_loop_cost"] = d.h2 ? json(d.designed_loop_cost) : json(nullptr);
  if (d.h2)
    j["structured_h2"] = {{"start", d.start},
                          {"start_note", d.start_note},
                          {"start_cost", d.h2->start_cost},
                          {"iterations", d.h2->iterations},
                          {"evaluations", d.h2->evaluations},
                          {"rejected_outside_disc", d.h2->rejected_outside_disc},
                          {"stop", jd::to_string(d.h2->stop)},
                          {"relative_gradient", d.h2->relative_gradient}};
  for (const auto& g : s.comparison) {
    json c = {{"h2_cost", g.analysis.h2_cost},
              {"cost_ratio", g.analysis.cost_ratio},
              {"spectral_radius", g.analysis.spectral_radius},
              {"design_ms", g.design_ms}};
    for (const auto& m : slowest_modes(g.analysis, s.model.period_s, 3))
      c["slowest_modes"].push_back({{"time_constant_s", m.time_constant_s},
                                    {"frequency_hz", m.frequency_hz},
                                    {"damping", nullable(m.damping)}});
    for (int i = 0; i < n; ++i) c["bandwidth_hz"].push_back(nullable(g.analysis.bandwidth_hz(i)));
    for (const auto& r : g.margins) c["delay_margin_samples"][r.loop] = r.margin.margin_samples;
    j["comparison"][g.name] = c;
  }
  if (s.structure == jd::Structure::kDecentralized) {
    json g = json::array();
    for (int i = 0; i < n; ++i) g.push_back(matrix_json(d.K.block(i, 5 * i, 1, 5))[0]);
    j["gains"] = g;
  } else {
    j["K"] = matrix_json(d.K);
  }
  j["lmi_objective"] = d.lmi ? json(d.lmi->objective) : json(nullptr);
  j["h2_cost"] = a.h2_cost;
  j["lqr_h2_cost"] = a.lqr_h2_cost;
  j["cost_ratio"] = a.cost_ratio;
  j["spectral_radius"] = a.spectral_radius;
  j["decision_variables"] = s.decision_variables;
  j["solve_ms"] = s.solve_ms;
  j["solver_status"] = s.solver_status;
  if (d.lmi) {
    j["solver_code"] = d.lmi->info.solver_code;
    j["iterations"] = d.lmi->info.iterations;
  }
  json modes = json::array();
  for (const auto& m : a.modes)
    modes.push_back({{"frequency_hz", m.frequency_hz},
                     {"damping", nullable(m.damping)},
                     {"abs_z", std::abs(m.z)}});
  j["modes"] = modes;
  json bw = json::array();
  for (int i = 0; i < n; ++i) bw.push_back(nullable(a.bandwidth_hz(i)));
  j["bandwidth_hz"] = bw;
  return j;
}

json model_json(const DesignStudy& s) {
  const auto& m = s.model;
  json j;
  j["T"] = m.period_s;
  j["A"] = matrix_json(m.A);
  j["B"] = matrix_json(m.B);
  j["Br"] = matrix_json(m.Br);
  j["Q"] = matrix_json(m.Q);
  j["R"] = matrix_json(m.R);
  j["beta"] = m.beta;
  j["delta"] = m.delta;
  j["state_order"] = "per_joint";
  j["per_joint_state"] = {"q", "qd", "theta", "thetad", "z"};
  j["integrator_on"] = jd::to_string(m.integrator);
  j["num_joints"] = s.num_joints;
  return j;
}

jd::GainSet design_gain_set(const DesignStudy& s) {
  if (!s.decentralized_gain)
    throw ConfigError("--gains-out: the " + jd::to_string(s.structure) +
                      " gain is centralized; gains files hold per-joint (decentralized) gains "
                      "only (use --structure decentralized)");
  jd::GainSet g = jd::gains_from_matrix(s.design.K);
  g.robot = s.robot;
  g.integrator_on = jd::to_string(s.model.integrator);
  g.period_s = s.model.period_s;
  g.h2_cost = s.design.analysis.h2_cost;
  return g;
}

void write_json_file(const std::filesystem::path& path, const json& j) {
  std::ofstream f(path);
  if (!f) throw ConfigError(path.string() + ": cannot open for writing");
  f << j.dump(1) << "\n";
  if (!f) throw ConfigError(path.string() + ": write failed");
}

}  // namespace jointnet::deploy
