#include "jointnet/deploy/experiments/experiment.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "jointnet/error.hpp"

namespace jointnet::deploy {
namespace {

using agents::ReferenceKind;
using agents::ReferenceSpec;

ReferenceSpec spec(ReferenceKind kind, double start_s, double T, double amplitude = 0.0,
                   double frequency = 0.0, double offset = 0.0) {
  ReferenceSpec s;
  s.kind = kind;
  s.amplitude_rad = amplitude;
  s.frequency_hz = frequency;
  s.offset_rad = offset;
  s.period_s = T;
  s.start_tick = static_cast<std::uint64_t>(std::llround(start_s / T));
  s.version = 1;
  return s;
}

Phase step_phase(const std::string& name, int n, double T, double len, double amplitude,
                 const std::vector<int>& joints) {
  Phase p;
  p.name = name;
  p.duration_s = len;
  p.references.assign(static_cast<std::size_t>(n), spec(ReferenceKind::kHold, 0.0, T));
  for (int j : joints) {
    p.references[static_cast<std::size_t>(j - 1)] =
        spec(ReferenceKind::kStep, kSettleS, T, amplitude);
    AnalysisWindow w;
    w.joint = j;
    w.label = "step";
    w.from_s = kSettleS;
    w.to_s = len;
    w.step_rad = amplitude;
    p.windows.push_back(w);
  }
  return p;
}

// The paper's sine test: sines on every joint but joint 2, which follows 10°(1 − cos) (a cosine
// with offset A and amplitude −A), all from kSettleS; fitted after one period of transient.
Phase sine_phase(int n, double T, double len, double amplitude) {
  Phase p;
  p.name = "sine";
  p.duration_s = len;
  for (int j = 1; j <= n; ++j) {
    const bool cosine = j == 2;
    p.references.push_back(
        cosine ? spec(ReferenceKind::kCosine, kSettleS, T, -amplitude, 1.0, amplitude)
               : spec(ReferenceKind::kSine, kSettleS, T, amplitude, 1.0));
    AnalysisWindow w;
    w.joint = j;
    w.kind = AnalysisWindow::Kind::kSine;
    w.label = cosine ? "cosine" : "sine";
    w.from_s = kSettleS + 1.0;
    w.to_s = len;
    w.frequency_hz = 1.0;
    p.windows.push_back(w);
  }
  return p;
}

}  // namespace

std::uint64_t Phase::ticks(double period_s) const {
  return static_cast<std::uint64_t>(std::llround(duration_s / period_s));
}

double Experiment::duration_s() const {
  double d = 0.0;
  for (const auto& p : phases) d += p.duration_s;
  return d;
}

Experiment make_experiment(const std::string& name, int n, double T, double duration_s,
                           double amplitude) {
  if (n < 1) throw ConfigError("make_experiment: need at least one joint");
  if (!(T > 0.0)) throw ConfigError("make_experiment: period must be > 0");
  if (!std::isfinite(amplitude) || amplitude == 0.0) {
    throw ConfigError("make_experiment: amplitude must be finite and non-zero");
  }
  if (duration_s != 0.0 && !(duration_s > kSettleS + 0.5 && std::isfinite(duration_s))) {
    throw ConfigError("make_experiment: --duration must be > " + std::to_string(kSettleS + 0.5) +
                      " s");
  }
  const double step_len = duration_s > 0.0 ? duration_s : kSettleS + 4.0;
  const double sine_len = duration_s > 0.0 ? duration_s : kSettleS + 5.0;
  Experiment e;
  e.name = name;
  e.period_s = T;
  if (name == "paper") {
    for (int j = 1; j <= n; ++j) {
      e.phases.push_back(step_phase("step_j" + std::to_string(j), n, T, step_len, amplitude, {j}));
    }
    e.phases.push_back(sine_phase(n, T, sine_len, amplitude));
  } else if (name == "step") {
    std::vector<int> all;
    for (int j = 1; j <= n; ++j) all.push_back(j);
    e.phases.push_back(step_phase("step", n, T, step_len, amplitude, all));
  } else if (name == "sine") {
    e.phases.push_back(sine_phase(n, T, sine_len, amplitude));
  } else {
    throw ConfigError("unknown experiment '" + name +
                      "' (expected paper, step, sine or a .yaml file)");
  }
  return e;
}

std::vector<ShortStepWindow> short_step_windows(const Experiment& e,
                                                const std::vector<double>& settling_s) {
  std::vector<ShortStepWindow> out;
  for (const Phase& p : e.phases)
    for (const AnalysisWindow& w : p.windows) {
      if (w.kind != AnalysisWindow::Kind::kStep || w.joint < 1 ||
          w.joint > static_cast<int>(settling_s.size()))
        continue;
      const double ts = settling_s[static_cast<std::size_t>(w.joint - 1)];
      if (!std::isfinite(ts)) continue;
      const double needed = kStepWindowMargin * ts / 0.9;
      if (w.to_s - w.from_s < needed)
        out.push_back({p.name, w.joint, w.to_s - w.from_s, ts, needed});
    }
  return out;
}

std::string describe_short_step_windows(const std::vector<ShortStepWindow>& short_windows,
                                        const std::string& source, bool duration_option) {
  if (short_windows.empty()) return "";
  const auto worst = std::max_element(
      short_windows.begin(), short_windows.end(), [](const auto& a, const auto& b) {
        return a.needed_window_s - a.window_s < b.needed_window_s - b.window_s;
      });
  const auto fmt = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return std::string(b);
  };
  std::string s = source + ": the step window of phase " + worst->phase + " is " +
                  fmt(worst->window_s) + " s, but joint " + std::to_string(worst->joint) +
                  " settles (2 %) in " + fmt(worst->settling_s) +
                  " s by its design, and `settled` judges the window's last 10 %, where the "
                  "joint is still settling: the check fails or passes by chance";
  if (duration_option) {
    // The built-in phases step after kSettleS: the whole phase must be that much longer.
    const double d = std::ceil(2.0 * (kSettleS + worst->needed_window_s)) / 2.0;
    s += "; give --duration " + fmt(d) + " or more";
  } else {
    s += "; make the window at least " + fmt(worst->needed_window_s) + " s long";
  }
  return s;
}

namespace {

[[noreturn]] void bad(const std::filesystem::path& f, const std::string& field,
                      const std::string& msg) {
  throw ConfigError(f.string() + ": " + field + ": " + msg);
}

double number(const std::filesystem::path& f, const YAML::Node& n, const std::string& field) {
  if (!n) bad(f, field, "missing required field");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    bad(f, field,
        "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "'");
  }
  if (!std::isfinite(v)) bad(f, field, "value " + n.Scalar() + " is not finite");
  return v;
}

int joint_number(const std::filesystem::path& f, const YAML::Node& n, const std::string& field,
                 int num_joints) {
  const double v = number(f, n, field);
  if (v != std::floor(v) || v < 1 || v > num_joints) {
    bad(f, field,
        "value " + n.Scalar() + " must be a joint number 1.." + std::to_string(num_joints));
  }
  return static_cast<int>(v);
}

void only_keys(const std::filesystem::path& f, const YAML::Node& n, const std::string& field,
               const std::vector<std::string>& allowed) {
  if (!n.IsMap()) bad(f, field, "expected a mapping");
  for (const auto& kv : n) {
    const auto k = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      bad(f, field + "." + k, "unknown field '" + k + "' (expected one of: " + list + ")");
    }
  }
}

}  // namespace

namespace {

ReferenceKind reference_kind(const std::filesystem::path& f, const YAML::Node& n,
                             const std::string& field) {
  if (!n) bad(f, field, "missing required field");
  const auto kind = n.as<std::string>();
  if (kind == "hold") return ReferenceKind::kHold;
  if (kind == "step") return ReferenceKind::kStep;
  if (kind == "sine") return ReferenceKind::kSine;
  if (kind == "cosine") return ReferenceKind::kCosine;
  bad(f, field, "value '" + kind + "' must be hold, step, sine or cosine");
}

/// references[i] of phase `p` (at `q`, e.g. "phases[0].references[1]") into p.references.
void load_reference(const std::filesystem::path& f, const YAML::Node& r, const std::string& q,
                    int n, double T, Phase& p) {
  only_keys(f, r, q, {"joint", "kind", "start_s", "amplitude_rad", "frequency_hz", "offset_rad"});
  const int j = joint_number(f, r["joint"], q + ".joint", n);
  const ReferenceKind k = reference_kind(f, r["kind"], q + ".kind");
  const double start = r["start_s"] ? number(f, r["start_s"], q + ".start_s") : 0.0;
  if (start < 0 || start >= p.duration_s)
    bad(f, q + ".start_s", "value " + std::to_string(start) + " must be in [0, duration_s)");
  const auto opt = [&](const char* key) { return r[key] ? number(f, r[key], q + "." + key) : 0.0; };
  const double freq = opt("frequency_hz");
  if ((k == ReferenceKind::kSine || k == ReferenceKind::kCosine) && !(freq > 0.0))
    bad(f, q + ".frequency_hz", "a sine or cosine needs frequency_hz > 0");
  p.references[static_cast<std::size_t>(j - 1)] =
      spec(k, start, T, opt("amplitude_rad"), freq, opt("offset_rad"));
}

/// analyze[i] of phase `p` (at `q`) as an analysis window.
AnalysisWindow load_window(const std::filesystem::path& f, const YAML::Node& a,
                           const std::string& q, int n, const Phase& p) {
  only_keys(f, a, q,
            {"joint", "kind", "from_s", "to_s", "initial_rad", "step_rad", "frequency_hz"});
  AnalysisWindow w;
  w.joint = joint_number(f, a["joint"], q + ".joint", n);
  const auto kind = a["kind"] ? a["kind"].as<std::string>() : std::string();
  w.from_s = number(f, a["from_s"], q + ".from_s");
  w.to_s = a["to_s"] ? number(f, a["to_s"], q + ".to_s") : p.duration_s;
  if (!(w.from_s >= 0 && w.to_s > w.from_s && w.to_s <= p.duration_s + 1e-9))
    bad(f, q, "needs 0 <= from_s < to_s <= duration_s");
  if (kind == "step") {
    w.kind = AnalysisWindow::Kind::kStep;
    w.step_rad = number(f, a["step_rad"], q + ".step_rad");
    if (w.step_rad == 0.0) bad(f, q + ".step_rad", "must not be 0");
    w.initial_rad = a["initial_rad"] ? number(f, a["initial_rad"], q + ".initial_rad") : 0.0;
  } else if (kind == "sine") {
    w.kind = AnalysisWindow::Kind::kSine;
    w.frequency_hz = number(f, a["frequency_hz"], q + ".frequency_hz");
    if (!(w.frequency_hz > 0.0)) bad(f, q + ".frequency_hz", "must be > 0");
  } else {
    bad(f, q + ".kind", "value '" + kind + "' must be step or sine");
  }
  w.label = kind;
  return w;
}

/// A YAML list at `field` of `node` (absent: empty), or an error naming the field.
YAML::Node optional_list(const std::filesystem::path& f, const YAML::Node& node, const char* key,
                         const std::string& field) {
  const YAML::Node list = node[key];
  if (list && !list.IsSequence()) bad(f, field, "expected a list");
  return list;
}

Phase load_phase(const std::filesystem::path& f, const YAML::Node& ph, std::size_t index, int n,
                 double T) {
  const std::string pp = "phases[" + std::to_string(index) + "]";
  only_keys(f, ph, pp, {"name", "duration_s", "references", "analyze"});
  Phase p;
  p.name = ph["name"] ? ph["name"].as<std::string>() : "phase" + std::to_string(index + 1);
  p.duration_s = number(f, ph["duration_s"], pp + ".duration_s");
  if (!(p.duration_s > 0.0)) bad(f, pp + ".duration_s", "must be > 0");
  p.references.assign(static_cast<std::size_t>(n), spec(ReferenceKind::kHold, 0.0, T));
  const YAML::Node refs = optional_list(f, ph, "references", pp + ".references");
  for (std::size_t i = 0; refs && i < refs.size(); ++i)
    load_reference(f, refs[i], pp + ".references[" + std::to_string(i) + "]", n, T, p);
  const YAML::Node windows = optional_list(f, ph, "analyze", pp + ".analyze");
  for (std::size_t i = 0; windows && i < windows.size(); ++i)
    p.windows.push_back(
        load_window(f, windows[i], pp + ".analyze[" + std::to_string(i) + "]", n, p));
  return p;
}

}  // namespace

Experiment load_experiment(const std::filesystem::path& f, int n, double T) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(f.string());
  } catch (const YAML::Exception& ex) {
    throw ConfigError(f.string() + ": cannot read the experiment: " + ex.what());
  }
  only_keys(f, root, "<top level>", {"experiment", "phases"});
  Experiment e;
  e.name = root["experiment"] ? root["experiment"].as<std::string>() : f.stem().string();
  e.period_s = T;
  const auto phases = root["phases"];
  if (!phases || !phases.IsSequence() || phases.size() == 0)
    bad(f, "phases", "expected a non-empty list");
  for (std::size_t i = 0; i < phases.size(); ++i)
    e.phases.push_back(load_phase(f, phases[i], i, n, T));
  return e;
}

}  // namespace jointnet::deploy
