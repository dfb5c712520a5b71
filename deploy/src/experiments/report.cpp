#include "jointnet/deploy/experiments/report.hpp"
#include "jointnet/error.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/analysis/latency.hpp"
#include "jointnet/deploy/analysis/metrics.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

// NaN and infinities are not JSON: they become null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

struct Columns {
  std::vector<double> t, r, y, u;
};

// A tick whose command did not arrive (realtime) has r and u NaN in the trace; the plant held the
// previous voltage then, and the reference is a function of time, so both are carried forward.
Columns window_columns(const deploy::Trace& tr, int joint) {
  Columns c;
  const auto j = static_cast<Eigen::Index>(joint - 1);
  double r_last = 0.0, u_last = 0.0;
  for (std::size_t k = 0; k < tr.rows; ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    c.t.push_back(tr.time_s[k]);
    if (std::isfinite(tr.reference(row, j))) r_last = tr.reference(row, j);
    if (std::isfinite(tr.u(row, j))) u_last = tr.u(row, j);
    c.r.push_back(r_last);
    c.y.push_back(tr.x_true(row, j));
    c.u.push_back(u_last);
  }
  return c;
}

Columns slice(const Columns& c, double to_s) {
  Columns s;
  for (std::size_t k = 0; k < c.t.size(); ++k) {
    if (c.t[k] > to_s + 1e-12) break;
    s.t.push_back(c.t[k]);
    s.r.push_back(c.r[k]);
    s.y.push_back(c.y[k]);
    s.u.push_back(c.u[k]);
  }
  return s;
}

using nlohmann::json;

/// Finite everywhere, and over the last 20 % of the phase every joint stays within
/// 2 max|r| + 0.05 rad of its reference (a diverging loop leaves that band; a lagging but stable
/// sine tracker does not).
/// Joints in `faulted` (index joint − 1) lost their controller: not judged.
bool phase_stable(const Trace& tr, const std::vector<bool>& faulted) {
  if (tr.rows == 0 || !tr.x_true.allFinite()) return false;
  for (int j = 1; j <= tr.num_joints; ++j) {
    if (faulted[static_cast<std::size_t>(j - 1)]) continue;
    const Columns c = window_columns(tr, j);
    double rmax = 0.0;
    for (double r : c.r) rmax = std::max(rmax, std::abs(r));
    for (std::size_t k = c.t.size() - c.t.size() / 5; k < c.t.size(); ++k)
      if (std::abs(c.y[k] - c.r[k]) > 2.0 * rmax + 0.05) return false;
  }
  return true;
}

/// The largest finite |u| of the trace, and whether every one is below its joint's limit (the
/// joints in `faulted` not judged).
std::pair<double, bool> voltage_figures(const Trace& tr, const std::vector<double>& vmax,
                                        const std::vector<bool>& faulted) {
  double max_u = 0.0;
  bool under = true;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(tr.rows); ++k) {
    for (int j = 0; j < tr.num_joints; ++j) {
      if (faulted[static_cast<std::size_t>(j)]) continue;
      const double u = tr.u(k, j);
      if (!std::isfinite(u)) continue;
      max_u = std::max(max_u, std::abs(u));
      if (std::abs(u) >= vmax[static_cast<std::size_t>(j)] - 1e-9) under = false;
    }
  }
  return {max_u, under};
}

/// The step figures of window `w` (its link's value at the step need not be exactly home: the
/// start-up transient).
json step_json(const std::string& phase, const AnalysisWindow& w, const Columns& c) {
  double y0 = w.initial_rad;
  for (std::size_t k = 0; k < c.t.size(); ++k) {
    if (c.t[k] >= w.from_s) {
      y0 = c.y[k];
      break;
    }
  }
  const auto m = step_metrics(c.t, c.y, c.u, w.from_s, y0, w.step_rad);
  return {{"phase", phase},
          {"rise_time_s", num(m.rise_time_s)},
          {"overshoot_pct", num(m.overshoot_pct)},
          {"settling_time_s", num(m.settling_time_s)},
          {"settled", m.settled},
          {"initial_rad", num(y0)},
          {"final_value_rad", num(m.final_value_rad)},
          {"steady_state_error_rad", num(m.steady_state_error_rad)},
          {"max_abs_u_v", num(m.max_abs_u_v)}};
}

json sine_json(const std::string& phase, const AnalysisWindow& w, const Columns& c) {
  const auto m = sine_metrics(c.t, c.r, c.y, w.frequency_hz, w.from_s);
  return {{"phase", phase},
          {"signal", w.label},
          {"frequency_hz", w.frequency_hz},
          {"gain_db", num(m.gain_db)},
          {"phase_deg", num(m.phase_deg)},
          {"rms_error_rad", num(m.rms_error_rad)}};
}

/// The summary as it accumulates over the phases.
struct Totals {
  std::size_t ticks = 0;
  double wall_s = 0.0, sim_s = 0.0, max_abs_u_v = 0.0;
  long missed = 0;
  HopSamples hops;  ///< every phase's, pooled: the one loop-latency definition (latency.hpp)
  bool stable = true, settled = true, under_limit = true;
  bool versions_checked = false, only_designer_versions = true;  ///< issue 12
  json versions = json::array(), unpublished = json::array();
  json faults = json::array();  ///< issue 12: agents that ended while the plant ran
  bool resumes_checked = false, bumpless_resume = true;
  json phases = json::array();
  std::vector<json> joints;
};

json span_json(const std::string& phase, const VersionSpan& v) {
  return {{"phase", phase},           {"joint", v.joint},     {"version", v.version},
          {"from_tick", v.from_tick}, {"to_tick", v.to_tick}, {"commands", v.commands}};
}

/// Which joint ran which gains version from which tick, and (launched runs) whether the
/// designer published every one of them (issue 12: a foreign writer on a gains topic).
void add_versions(Totals& t, const PhaseResult& pr) {
  const std::vector<VersionSpan> spans = version_spans(pr.trace);
  for (const VersionSpan& v : spans) t.versions.push_back(span_json(pr.phase->name, v));
  if (!pr.designer_versions) return;
  t.versions_checked = true;
  for (const VersionSpan& v : unpublished_spans(spans, *pr.designer_versions)) {
    t.only_designer_versions = false;
    t.unpublished.push_back(span_json(pr.phase->name, v));
  }
}

/// Adds the phase's last AgentStatus counters of refused samples (issue 12, bad data on the wire)
/// to each joint's "refused" object: summed over the phases (each phase has fresh agents).
void add_refusals(Totals& t, const PhaseResult& pr) {
  for (const dds::StatusSample& s : pr.agent_status) {
    if (s.joint_id < 1 || s.joint_id > t.joints.size()) continue;
    json& r = t.joints[static_cast<std::size_t>(s.joint_id - 1)]["refused"];
    if (!r.is_object()) r = json::object();
    const auto add = [&](const char* key, std::uint64_t n) {
      r[key] = r.value(key, std::uint64_t{0}) + n;
    };
    add("foreign_samples", s.foreign_samples_dropped);
    add("stale_states", s.stale_samples_dropped);
    add("malformed_states", s.malformed_states_refused);
    add("far_tick_states", s.far_tick_states_refused);
    add("session_states", s.session_states_refused);
    add("tick_resyncs", s.tick_resyncs);
    add("gains", s.gains_rejected);
    add("stale_gains", s.stale_gains_refused);
    add("commits_ignored", s.commits_ignored);
    add("references", s.references_rejected);
  }
}

/// Per joint (index joint − 1): its agent ended while the plant ran.
std::vector<bool> faulted_joints(const PhaseResult& pr) {
  std::vector<bool> f(static_cast<std::size_t>(std::max(pr.trace.num_joints, 0)), false);
  for (const AgentFault& a : pr.faults)
    if (a.joint >= 1 && a.joint <= pr.trace.num_joints)
      f[static_cast<std::size_t>(a.joint - 1)] = true;
  return f;
}

/// The tick of the first drive event of `kind` for `joint` at or after `from` in the plant's
/// summary (drives.events), or -1.
std::int64_t drive_event_tick(const json& plant, const char* kind, int joint, std::int64_t from) {
  if (!plant.is_object() || !plant.contains("drives")) return -1;
  for (const json& e : plant["drives"].value("events", json::array()))
    if (e.value("kind", "") == kind && e.value("joint", 0) == joint &&
        e.value("tick", std::int64_t{-1}) >= from)
      return e["tick"].get<std::int64_t>();
  return -1;
}

/// One fault as summary.json records it; a restarted joint's resume figures are checked (its
/// voltage jump ≤ 3× its typical per-tick change over the ticks before the fault).
json fault_json(Totals& t, const PhaseResult& pr, const AgentFault& f) {
  json j = {{"phase", pr.phase->name},
            {"joint", f.joint},
            {"at_s", f.at_s},
            {"status", f.status},
            {"injected", f.injected},
            {"what", f.what},
            {"restarted_at_s", f.restarted_at_s >= 0.0 ? json(f.restarted_at_s) : json()}};
  const std::int64_t safe = drive_event_tick(pr.plant_summary, "safe", f.joint, 0);
  j["safe_tick"] = safe >= 0 ? json(safe) : json();
  const std::int64_t resumed =
      safe >= 0 ? drive_event_tick(pr.plant_summary, "resumed", f.joint, safe) : -1;
  j["resumed_tick"] = resumed >= 0 ? json(resumed) : json();
  if (f.restarted_at_s < 0.0) return j;
  t.resumes_checked = true;
  if (resumed < 1) {  // restarted, but its commands never took the drive back
    t.bumpless_resume = false;
    return j;
  }
  const VoltageJump v = voltage_jump(pr.trace, f.joint - 1, static_cast<std::size_t>(resumed), 100,
                                     static_cast<std::size_t>(safe));
  j["resume"] = {{"tick", resumed},
                 {"jump_v", num(v.jump_v)},
                 {"max_change_first_10_ticks_v", num(v.max_after_v)},
                 {"ratio_first_10_ticks", num(v.max_after_v / v.typical_v)},
                 {"typical_change_v", num(v.typical_v)},
                 {"ratio", num(v.ratio)}};
  t.bumpless_resume = t.bumpless_resume && std::isfinite(v.ratio) && v.ratio <= 3.0;
  return j;
}

void add_phase(Totals& t, const PhaseResult& pr, const std::vector<double>& vmax) {
  const Trace& tr = pr.trace;
  const Phase& ph = *pr.phase;
  t.ticks += tr.rows;
  t.sim_s += static_cast<double>(tr.rows) * tr.period_s;
  t.wall_s += pr.wall_s;
  if (pr.plant_summary.is_object()) t.missed += pr.plant_summary.value("missed_commands", 0L);
  t.hops.append(hop_samples(tr));
  const std::vector<bool> faulted = faulted_joints(pr);
  const bool stable = phase_stable(tr, faulted);
  t.stable = t.stable && stable;
  const auto [max_u, under] = voltage_figures(tr, vmax, faulted);
  t.max_abs_u_v = std::max(t.max_abs_u_v, max_u);
  t.under_limit = t.under_limit && under;
  for (const auto& w : ph.windows) {
    json& joint = t.joints[static_cast<std::size_t>(w.joint - 1)];
    const Columns c = slice(window_columns(tr, w.joint), w.to_s);
    const bool lost = faulted[static_cast<std::size_t>(w.joint - 1)];
    const char* key = w.kind == AnalysisWindow::Kind::kStep ? "step" : "sine";
    joint[key] =
        w.kind == AnalysisWindow::Kind::kStep ? step_json(ph.name, w, c) : sine_json(ph.name, w, c);
    if (lost) joint[key]["faulted"] = true;  // reported, not judged: its controller was lost
    if (w.kind == AnalysisWindow::Kind::kStep && !lost)
      t.settled = t.settled && joint["step"]["settled"].get<bool>();
  }
  json faulted_list = json::array();
  for (std::size_t j = 0; j < faulted.size(); ++j)
    if (faulted[j]) faulted_list.push_back(j + 1);
  for (const AgentFault& f : pr.faults) t.faults.push_back(fault_json(t, pr, f));
  t.phases.push_back({{"name", ph.name},
                      {"ticks", tr.rows},
                      {"wall_s", pr.wall_s},
                      {"stable", stable},
                      {"faulted_joints", faulted_list}});
}

json latency_json(const HopSamples& hops) {
  const auto p = percentiles(hops.loop_us);
  return {{"p50", p.p50},   {"p90", p.p90}, {"p99", p.p99},
          {"p999", p.p999}, {"max", p.max}, {"count", p.count}};
}

}  // namespace

nlohmann::json summarize(const Experiment& e, const std::vector<PhaseResult>& phases,
                         const std::string& mode, const std::vector<double>& vmax) {
  const int n = phases.empty() ? 0 : phases.front().trace.num_joints;
  Totals t;
  for (int j = 1; j <= n; ++j) t.joints.push_back({{"joint", j}});
  for (const auto& pr : phases) {
    add_phase(t, pr, vmax);
    add_versions(t, pr);
    add_refusals(t, pr);
  }
  json s;
  s["mode"] = mode;
  s["experiment"] = e.name;
  s["ticks"] = t.ticks;
  s["sim_s"] = t.sim_s;
  s["wall_s"] = t.wall_s;
  s["realtime_factor"] = t.wall_s > 0.0 ? num(t.sim_s / t.wall_s) : json();
  s["missed_ticks"] = t.missed;
  s["missed_ticks_pct"] = t.ticks > 0 ? 100.0 * static_cast<double>(t.missed) /
                                            (static_cast<double>(t.ticks) * std::max(n, 1))
                                      : 0.0;
  if (!t.hops.loop_us.empty()) s["latency_us"] = latency_json(t.hops);
  s["max_abs_u_v"] = t.max_abs_u_v;
  s["voltage_limit_v"] = vmax;
  s["phases"] = t.phases;
  s["joints"] = t.joints;
  s["gains_versions"] = t.versions;
  s["checks"] = {{"stable", t.stable},
                 {"settled", t.settled},
                 {"under_voltage_limit", t.under_limit},
                 {"passed", t.stable && t.settled && t.under_limit}};
  s["faults"] = t.faults;
  if (t.resumes_checked) {
    s["checks"]["bumpless_resume"] = t.bumpless_resume;
    s["checks"]["passed"] = s["checks"]["passed"].get<bool>() && t.bumpless_resume;
  }
  if (t.versions_checked) {
    s["unpublished_versions"] = t.unpublished;
    s["checks"]["only_designer_versions"] = t.only_designer_versions;
    s["checks"]["passed"] = s["checks"]["passed"].get<bool>() && t.only_designer_versions;
  }
  return s;
}

void write_merged_trace(const std::filesystem::path& path, const std::vector<PhaseResult>& phases) {
  const auto tmp = path.string() + ".partial";
  std::ofstream out(tmp);
  if (!out) throw Error(ExitCode::kError, path.string() + ": cannot open for writing");
  const int n = phases.empty() ? 0 : phases.front().trace.num_joints;
  out << "phase,tick,t";
  for (int j = 1; j <= n; ++j) {
    for (const char* c : {"r", "q", "th", "m_q", "m_th", "u"}) out << ',' << c << j;
  }
  out << '\n';
  const auto put = [&](double v) {
    out << ',';
    write_exact(out, v);
  };
  double t0 = 0.0;
  for (const auto& pr : phases) {
    const auto& tr = pr.trace;
    for (std::size_t k = 0; k < tr.rows; ++k) {
      const auto row = static_cast<Eigen::Index>(k);
      out << pr.phase->name << ',' << tr.tick[k];
      put(t0 + tr.time_s[k]);
      for (int j = 0; j < n; ++j) {
        put(tr.reference(row, j));
        put(tr.x_true(row, j));
        put(tr.x_true(row, 2 * n + j));
        put(tr.x_measured(row, j));
        put(tr.x_measured(row, 2 * n + j));
        put(tr.u(row, j));
      }
      out << '\n';
    }
    t0 += static_cast<double>(tr.rows) * tr.period_s;
  }
  out.close();
  if (!out) throw Error(ExitCode::kError, path.string() + ": write failed");
  std::filesystem::rename(tmp, path);
}

namespace {
std::string fmt(const nlohmann::json& v, int decimals, double scale = 1.0) {
  return format_fixed(v, decimals, scale);
}

/// " of 24 V" (every joint's V_max the same), " of 24-48 V" (the range), "" (not recorded).
std::string limit_text(const nlohmann::json& s) {
  const auto it = s.find("voltage_limit_v");
  if (it == s.end() || !it->is_array() || it->empty()) return "";
  double lo = 1e300, hi = -1e300;
  for (const auto& v : *it) {
    lo = std::min(lo, v.get<double>());
    hi = std::max(hi, v.get<double>());
  }
  return " of " + fmt(lo, 0) + (hi > lo ? "-" + fmt(hi, 0) : std::string()) + " V";
}

/// The faults (--on-fault continue): which joint, when, what, and its resume.
void print_faults(std::ostream& out, const nlohmann::json& s) {
  if (!s.contains("faults") || s["faults"].empty()) return;
  out << "\n";
  for (const auto& f : s["faults"]) {
    out << "fault in phase " << f["phase"].get<std::string>() << ": "
        << f["what"].get<std::string>();
    if (!f["safe_tick"].is_null())
      out << "; its drive safe from tick " << f["safe_tick"].get<std::int64_t>();
    if (f.contains("resume"))
      out << "; restarted, resumed at tick " << f["resume"]["tick"].get<std::int64_t>()
          << " with a jump of " << fmt(f["resume"]["jump_v"], 4) << " V, at most "
          << fmt(f["resume"]["max_change_first_10_ticks_v"], 4)
          << " V per tick over its first 10 ticks (" << fmt(f["resume"]["ratio"], 2)
          << "x its typical per-tick change)";
    else if (!f["restarted_at_s"].is_null())
      out << "; restarted, but its drive never resumed";
    out << "; joint " << f["joint"].get<int>()
        << "'s figures are reported as faulted, the checks judge the other joints\n";
  }
}
}  // namespace

void print_summary_table(std::ostream& out, const nlohmann::json& s) {
  out << "\njointnet run: experiment " << s["experiment"].get<std::string>() << ", mode "
      << s["mode"].get<std::string>() << ", " << s["ticks"] << " ticks, " << fmt(s["wall_s"], 1)
      << " s wall (" << fmt(s["realtime_factor"], 2) << "x real time)";
  if (s["mode"] == "realtime") out << ", missed commands " << s["missed_ticks"];
  out << "\n\n";
  out << " joint | step: rise (s)  overshoot (%)  settling (s)  ss error (mrad)  max |u| (V) |"
         " sine: gain (dB)  phase (deg)  rms err (mrad)\n";
  out << "-------+------------------------------------------------------------------------+"
         "---------------------------------------------\n";
  for (const auto& j : s["joints"]) {
    out << std::setw(6) << j["joint"].get<int>() << " |";
    if (j.contains("step")) {
      const auto& st = j["step"];
      out << std::setw(16) << fmt(st["rise_time_s"], 3) << std::setw(15)
          << fmt(st["overshoot_pct"], 1) << std::setw(14) << fmt(st["settling_time_s"], 2)
          << std::setw(17) << fmt(st["steady_state_error_rad"], 2, 1e3) << std::setw(13)
          << fmt(st["max_abs_u_v"], 2) << " |";
    } else {
      out << std::setw(75) << " |";
    }
    if (j.contains("sine")) {
      const auto& si = j["sine"];
      out << std::setw(17) << fmt(si["gain_db"], 2) << std::setw(13) << fmt(si["phase_deg"], 1)
          << std::setw(16) << fmt(si["rms_error_rad"], 2, 1e3);
    }
    out << "\n";
  }
  if (s.contains("latency_us")) {
    const auto& l = s["latency_us"];
    out << "\nloop latency (state published -> command received by the plant): p50 "
        << fmt(l["p50"], 0) << " us, p99 " << fmt(l["p99"], 0) << " us, p99.9 " << fmt(l["p999"], 0)
        << " us, max " << fmt(l["max"], 0) << " us\n";
  }
  print_faults(out, s);
  const auto& c = s["checks"];
  out << "\nchecks: stable " << (c["stable"].get<bool>() ? "yes" : "NO")
      << ", every step settled (2%) " << (c["settled"].get<bool>() ? "yes" : "NO")
      << ", voltage under the limit " << (c["under_voltage_limit"].get<bool>() ? "yes" : "NO")
      << " (max |u| " << fmt(s["max_abs_u_v"], 2) << " V" << limit_text(s) << ")\n";
  if (c.contains("bumpless_resume"))
    out << "restarted agents resumed bumplessly (jump <= 3x typical) "
        << (c["bumpless_resume"].get<bool>() ? "yes" : "NO") << "\n";
  if (c.contains("only_designer_versions")) {
    out << "gains versions: only the designer's "
        << (c["only_designer_versions"].get<bool>() ? "yes" : "NO");
    for (const auto& v : s["unpublished_versions"])
      out << "; joint " << v["joint"].get<int>() << " ran v" << v["version"].get<std::int64_t>()
          << " (never published by the designer) from tick " << v["from_tick"].get<std::uint64_t>()
          << " in phase " << v["phase"].get<std::string>();
    out << "\n";
  }
  out << "paper (section IV-C, the 4-joint CompAct arm): bandwidth about 1 Hz, about 10% overshoot "
         "with feedforward 0.25, voltages far from its 24 V limit\n";
}

void write_report_md(const std::filesystem::path& dir, const nlohmann::json& s,
                     const std::vector<std::string>& plots) {
  std::ofstream md(dir / "report.md");
  md << "# jointnet run: " << s["experiment"].get<std::string>() << " ("
     << s["mode"].get<std::string>() << ")\n\n";
  std::ostringstream table;
  print_summary_table(table, s);
  md << "```\n" << table.str() << "```\n\n";
  if (s.contains("swap")) {  // jointnet run --swap-at (issue 5); the plots mark it
    const auto& w = s["swap"];
    md << "Live gain swap in every phase at t = " << w["at_s"].get<double>() << " s (tick "
       << w["activation_tick"].get<std::uint64_t>() << "), "
       << (w["bumpless"].get<bool>() ? "bumpless" : "without bumpless transfer")
       << (w["forced"].get<bool>() ? ", forced past the stability checks" : "")
       << ", new gains from " << w["source"].get<std::string>()
       << "; the vertical line on each plot marks it, and the phase traces (phases/*.trace.csv, "
          "columns gv1..gvn) give the active gains version per joint per tick.\n\n";
  }
  md << "Files: `summary.json` (every figure), `trace.csv` (per tick, per joint: reference, link "
        "and "
        "motor position true and measured, voltage), `logs/` (one log per process).\n\n";
  for (const auto& p : plots) md << "![" << p << "](" << p << ")\n\n";
}

}  // namespace jointnet::deploy
