#include "jointnet/deploy/experiment.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace jointnet::deploy {
namespace {

std::uint64_t to_tick(double t_s, double period_s) {
  return static_cast<std::uint64_t>(std::llround(t_s / period_s));
}

ReferenceSegment segment(agents::ReferenceKind kind, double start_s, double period_s,
                         double amplitude = 0.0, double frequency = 0.0, double offset = 0.0) {
  ReferenceSegment s;
  s.kind = kind;
  s.amplitude_rad = amplitude;
  s.frequency_hz = frequency;
  s.offset_rad = offset;
  s.period_s = period_s;
  s.start_tick = to_tick(start_s, period_s);
  return s;
}

void sort_schedules(Experiment& e) {
  for (auto& s : e.schedule) {
    std::stable_sort(s.begin(), s.end(), [](const auto& a, const auto& b) {
      return a.start_tick < b.start_tick;
    });
    if (s.empty() || s.front().start_tick != 0) {
      s.insert(s.begin(), segment(agents::ReferenceKind::kHold, 0.0, e.period_s));
    }
  }
}

// The paper's sine part from t0: sines on every joint but joint 2, which follows 10°(1 − cos),
// each starting 0.5 s into the phase from home.
void add_sines(Experiment& e, int n, double t0, double len, double amplitude) {
  const double T = e.period_s;
  const double start = t0 + 0.5;
  for (int j = 1; j <= n; ++j) {
    auto& s = e.schedule[static_cast<std::size_t>(j - 1)];
    s.push_back(segment(agents::ReferenceKind::kHold, t0, T));
    if (j == 2) {
      s.push_back(segment(agents::ReferenceKind::kCosine, start, T, -amplitude, 1.0, amplitude));
    } else {
      s.push_back(segment(agents::ReferenceKind::kSine, start, T, amplitude, 1.0, 0.0));
    }
    AnalysisWindow w;
    w.joint = j;
    w.kind = AnalysisWindow::Kind::kSine;
    w.label = j == 2 ? "cosine" : "sine";
    w.from_s = start + 1.0;  // one period of transient
    w.to_s = t0 + len;
    w.frequency_hz = 1.0;
    e.windows.push_back(w);
  }
}

}  // namespace

std::uint64_t Experiment::ticks() const { return to_tick(duration_s, period_s); }

double schedule_at(const std::vector<ReferenceSegment>& schedule, std::uint64_t tick) noexcept {
  if (schedule.empty()) return 0.0;
  const ReferenceSegment* cur = &schedule.front();
  for (const auto& s : schedule) {
    if (s.start_tick <= tick) cur = &s;
  }
  return agents::reference_at(*cur, tick);
}

Experiment make_experiment(const std::string& name, int n, double T, double duration_s,
                           double amplitude) {
  if (n < 1) throw std::invalid_argument("make_experiment: need at least one joint");
  if (!(T > 0.0)) throw std::invalid_argument("make_experiment: period must be > 0");
  Experiment e;
  e.name = name;
  e.period_s = T;
  e.schedule.resize(static_cast<std::size_t>(n));
  constexpr double kStepPhase = 4.0, kSinePhase = 5.0, kStepAt = 0.5;
  if (name == "paper") {
    for (int j = 1; j <= n; ++j) {
      const double t0 = (j - 1) * kStepPhase;
      for (int i = 1; i <= n; ++i) {
        e.schedule[static_cast<std::size_t>(i - 1)].push_back(segment(agents::ReferenceKind::kHold, t0, T));
      }
      e.schedule[static_cast<std::size_t>(j - 1)].push_back(
          segment(agents::ReferenceKind::kStep, t0 + kStepAt, T, amplitude));
      AnalysisWindow w;
      w.joint = j;
      w.label = "step";
      w.from_s = t0 + kStepAt;
      w.to_s = t0 + kStepPhase;
      w.step_rad = amplitude;
      e.windows.push_back(w);
    }
    add_sines(e, n, n * kStepPhase, kSinePhase, amplitude);
    e.duration_s = n * kStepPhase + kSinePhase;
  } else if (name == "step") {
    const double len = duration_s > 0.0 ? duration_s : kStepPhase;
    for (int j = 1; j <= n; ++j) {
      e.schedule[static_cast<std::size_t>(j - 1)].push_back(
          segment(agents::ReferenceKind::kStep, kStepAt, T, amplitude));
      AnalysisWindow w;
      w.joint = j;
      w.label = "step";
      w.from_s = kStepAt;
      w.to_s = len;
      w.step_rad = amplitude;
      e.windows.push_back(w);
    }
    e.duration_s = len;
  } else if (name == "sine") {
    const double len = duration_s > 0.0 ? duration_s : kSinePhase;
    add_sines(e, n, 0.0, len, amplitude);
    e.duration_s = len;
  } else {
    throw std::invalid_argument("unknown experiment '" + name +
                                "' (expected paper, step, sine or a .yaml file)");
  }
  sort_schedules(e);
  return e;
}

namespace {

[[noreturn]] void bad(const std::filesystem::path& f, const std::string& field,
                      const std::string& msg) {
  throw std::runtime_error(f.string() + ": " + field + ": " + msg);
}

double number(const std::filesystem::path& f, const YAML::Node& n, const std::string& field) {
  if (!n) bad(f, field, "missing required field");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    bad(f, field, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "'");
  }
  if (!std::isfinite(v)) bad(f, field, "value " + n.Scalar() + " is not finite");
  return v;
}

void only_keys(const std::filesystem::path& f, const YAML::Node& n, const std::string& field,
               const std::vector<std::string>& allowed) {
  if (!n.IsMap()) bad(f, field, "expected a mapping");
  for (const auto& kv : n) {
    const auto k = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      bad(f, field + "." + k, "unknown field '" + k + "'");
    }
  }
}

}  // namespace

Experiment load_experiment(const std::filesystem::path& f, int n, double T) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(f.string());
  } catch (const YAML::Exception& ex) {
    throw std::runtime_error(f.string() + ": cannot read the experiment: " + ex.what());
  }
  only_keys(f, root, "<top level>", {"experiment", "duration_s", "joints", "analyze"});
  Experiment e;
  e.name = root["experiment"] ? root["experiment"].as<std::string>() : f.stem().string();
  e.period_s = T;
  e.duration_s = number(f, root["duration_s"], "duration_s");
  if (!(e.duration_s > 0.0)) bad(f, "duration_s", "must be > 0");
  e.schedule.resize(static_cast<std::size_t>(n));
  const auto joints = root["joints"];
  if (!joints || !joints.IsSequence()) bad(f, "joints", "expected a list of {joint, segments}");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string p = "joints[" + std::to_string(i) + "]";
    only_keys(f, joints[i], p, {"joint", "segments"});
    const double jd = number(f, joints[i]["joint"], p + ".joint");
    if (jd != std::floor(jd) || jd < 1 || jd > n) {
      bad(f, p + ".joint", "value " + joints[i]["joint"].Scalar() + " must be a joint number 1.." + std::to_string(n));
    }
    const auto segs = joints[i]["segments"];
    if (!segs || !segs.IsSequence()) bad(f, p + ".segments", "expected a list");
    for (std::size_t s = 0; s < segs.size(); ++s) {
      const std::string q = p + ".segments[" + std::to_string(s) + "]";
      only_keys(f, segs[s], q, {"kind", "start_s", "amplitude_rad", "frequency_hz", "offset_rad"});
      if (!segs[s]["kind"]) bad(f, q + ".kind", "missing required field");
      const auto kind = segs[s]["kind"].as<std::string>();
      agents::ReferenceKind k;
      if (kind == "hold") k = agents::ReferenceKind::kHold;
      else if (kind == "step") k = agents::ReferenceKind::kStep;
      else if (kind == "sine") k = agents::ReferenceKind::kSine;
      else if (kind == "cosine") k = agents::ReferenceKind::kCosine;
      else bad(f, q + ".kind", "value '" + kind + "' must be hold, step, sine or cosine");
      const double start = number(f, segs[s]["start_s"], q + ".start_s");
      if (start < 0 || start >= e.duration_s) bad(f, q + ".start_s", "must be in [0, duration_s)");
      const double amp = segs[s]["amplitude_rad"] ? number(f, segs[s]["amplitude_rad"], q + ".amplitude_rad") : 0.0;
      const double freq = segs[s]["frequency_hz"] ? number(f, segs[s]["frequency_hz"], q + ".frequency_hz") : 0.0;
      const double off = segs[s]["offset_rad"] ? number(f, segs[s]["offset_rad"], q + ".offset_rad") : 0.0;
      if ((k == agents::ReferenceKind::kSine || k == agents::ReferenceKind::kCosine) && !(freq > 0.0)) {
        bad(f, q + ".frequency_hz", "a sine or cosine needs frequency_hz > 0");
      }
      e.schedule[static_cast<std::size_t>(jd - 1)].push_back(segment(k, start, T, amp, freq, off));
    }
  }
  if (const auto an = root["analyze"]) {
    if (!an.IsSequence()) bad(f, "analyze", "expected a list");
    for (std::size_t i = 0; i < an.size(); ++i) {
      const std::string p = "analyze[" + std::to_string(i) + "]";
      only_keys(f, an[i], p, {"joint", "kind", "from_s", "to_s", "initial_rad", "step_rad", "frequency_hz"});
      AnalysisWindow w;
      const double jd = number(f, an[i]["joint"], p + ".joint");
      if (jd != std::floor(jd) || jd < 1 || jd > n) bad(f, p + ".joint", "must be a joint number 1.." + std::to_string(n));
      w.joint = static_cast<int>(jd);
      const auto kind = an[i]["kind"] ? an[i]["kind"].as<std::string>() : "";
      w.from_s = number(f, an[i]["from_s"], p + ".from_s");
      w.to_s = number(f, an[i]["to_s"], p + ".to_s");
      if (!(w.from_s >= 0 && w.to_s > w.from_s && w.to_s <= e.duration_s + 1e-9)) {
        bad(f, p, "needs 0 <= from_s < to_s <= duration_s");
      }
      if (kind == "step") {
        w.kind = AnalysisWindow::Kind::kStep;
        w.step_rad = number(f, an[i]["step_rad"], p + ".step_rad");
        if (w.step_rad == 0.0) bad(f, p + ".step_rad", "must not be 0");
        w.initial_rad = an[i]["initial_rad"] ? number(f, an[i]["initial_rad"], p + ".initial_rad") : 0.0;
      } else if (kind == "sine") {
        w.kind = AnalysisWindow::Kind::kSine;
        w.frequency_hz = number(f, an[i]["frequency_hz"], p + ".frequency_hz");
        if (!(w.frequency_hz > 0.0)) bad(f, p + ".frequency_hz", "must be > 0");
      } else {
        bad(f, p + ".kind", "value '" + kind + "' must be step or sine");
      }
      w.label = kind;
      e.windows.push_back(w);
    }
  }
  sort_schedules(e);
  return e;
}

}  // namespace jointnet::deploy
