// report.html (see report.hpp): one self-contained page a person opens from the file system —
// the run, its checks, the summary table, the gains and their source, the swap and fault events,
// the latency, and every plot embedded as a base64 PNG (no file or network reference).
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sstream>
#include <tuple>

#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/experiments/report.hpp"
#include "jointnet/error.hpp"

namespace jointnet::deploy {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string fmt(const json& v, int decimals, double scale = 1.0) {
  return format_fixed(v, decimals, scale);
}

std::string yes_no(bool ok) {
  return ok ? "<td class=\"ok\">yes</td>" : "<td class=\"bad\">NO</td>";
}

const char* const kStyle = R"(<style>
body{font-family:sans-serif;margin:2em;max-width:72em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}
td,th{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}
th{background:#eee}td.l,th.l{text-align:left}
td.ok{background:#d8f0d8}td.bad{background:#f6d0d0;font-weight:bold}
figure{display:inline-block;margin:0.5em;vertical-align:top}
figcaption{font-size:0.85em;color:#555;text-align:center}
pre{background:#f6f6f6;padding:0.6em;overflow-x:auto;font-size:0.85em}
</style>)";

/// Counts the plots the browser decoded into <body data-plots-decoded="N"> (the headless
/// rendering test reads it; harmless for a person).
const char* const kLoadScript =
    "<script>window.addEventListener('load',function(){var n=0;"
    "for(var i of document.images){if(i.complete&&i.naturalWidth>0)n++;}"
    "document.body.setAttribute('data-plots-decoded',String(n));});</script>\n";

void run_section(std::ostream& h, const json& s) {
  h << "<h1>jointnet run: " << html_escape(s.value("experiment", "")) << " ("
    << html_escape(s.value("mode", "")) << ")</h1>\n<p>" << s.value("ticks", 0) << " ticks, "
    << fmt(s.value("sim_s", json()), 3) << " s simulated, " << fmt(s.value("wall_s", json()), 1)
    << " s wall (" << fmt(s.value("realtime_factor", json()), 2) << "&times; real time)";
  if (s.contains("domain")) h << ", DDS domain " << s["domain"];
  if (s.value("mode", "") == "realtime")
    h << ", missed commands " << s.value("missed_ticks", 0) << " ("
      << fmt(s.value("missed_ticks_pct", json()), 3) << " % of joint-ticks)";
  h << ".</p>\n";
}

void checks_section(std::ostream& h, const json& s) {
  h << "<h2>Checks</h2>\n<table class=\"checks\"><tr><th class=\"l\">check</th><th>passed</th>"
       "</tr>\n";
  const json& c = s.value("checks", json::object());
  for (const auto& [name, value] : c.items())
    if (value.is_boolean())
      h << "<tr><td class=\"l\">" << html_escape(name) << "</td>" << yes_no(value.get<bool>())
        << "</tr>\n";
  h << "</table>\n<p>Maximum |u| " << fmt(s.value("max_abs_u_v", json()), 2)
    << " V. Paper (section IV-C, the 4-joint CompAct arm): bandwidth about 1 Hz, about 10 % "
       "overshoot with feedforward 0.25, voltages far from its 24 V limit.</p>\n";
}

void joints_section(std::ostream& h, const json& s) {
  h << "<h2>Summary</h2>\n<table class=\"summary\"><tr><th>joint</th><th>step rise (s)</th>"
       "<th>overshoot (%)</th><th>settling (s)</th><th>ss error (mrad)</th><th>max |u| (V)</th>"
       "<th>sine gain (dB)</th><th>phase (deg)</th><th>rms error (mrad)</th></tr>\n";
  for (const auto& j : s.value("joints", json::array())) {
    h << "<tr><td>" << j.value("joint", 0) << "</td>";
    const json st = j.value("step", json::object());
    for (const auto& [key, dec, scale] :
         {std::tuple{"rise_time_s", 3, 1.0}, std::tuple{"overshoot_pct", 1, 1.0},
          std::tuple{"settling_time_s", 2, 1.0}, std::tuple{"steady_state_error_rad", 2, 1e3},
          std::tuple{"max_abs_u_v", 2, 1.0}})
      h << "<td>" << (st.contains(key) ? fmt(st[key], dec, scale) : "") << "</td>";
    const json si = j.value("sine", json::object());
    for (const auto& [key, dec, scale] :
         {std::tuple{"gain_db", 2, 1.0}, std::tuple{"phase_deg", 1, 1.0},
          std::tuple{"rms_error_rad", 2, 1e3}})
      h << "<td>" << (si.contains(key) ? fmt(si[key], dec, scale) : "") << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (!s.contains("latency_us")) return;
  const json& l = s["latency_us"];
  h << "<h3>Loop latency (state published &rarr; command received by the plant)</h3>\n"
       "<table class=\"latency\"><tr><th>p50 (&micro;s)</th><th>p90</th><th>p99</th>"
       "<th>p99.9</th><th>max</th><th>samples</th></tr>\n<tr>";
  for (const char* k : {"p50", "p90", "p99", "p999", "max"})
    h << "<td>" << fmt(l.value(k, json()), 0) << "</td>";
  h << "<td>" << l.value("count", 0) << "</td></tr></table>\n";
}

void gains_section(std::ostream& h, const fs::path& dir, const json& s) {
  h << "<h2>Gains</h2>\n<p>Source: " << html_escape(s.value("gains_source", "not recorded"))
    << ".</p>\n";
  const auto& versions = s.value("gains_versions", json::array());
  if (!versions.empty()) {
    h << "<table class=\"versions\"><tr><th class=\"l\">phase</th><th>joint</th><th>version</th>"
         "<th>from tick</th><th>to tick</th><th>commands</th></tr>\n";
    for (const auto& v : versions)
      h << "<tr><td class=\"l\">" << html_escape(v.value("phase", "")) << "</td><td>"
        << v.value("joint", 0) << "</td><td>v" << v.value("version", 0) << "</td><td>"
        << v.value("from_tick", 0) << "</td><td>" << v.value("to_tick", 0) << "</td><td>"
        << v.value("commands", 0) << "</td></tr>\n";
    h << "</table>\n";
  }
  if (fs::exists(dir / "gains.yaml"))
    h << "<details><summary>gains.yaml</summary><pre>" << html_escape(read_file(dir / "gains.yaml"))
      << "</pre></details>\n";
}

void events_section(std::ostream& h, const json& s) {
  h << "<h2>Swap and fault events</h2>\n";
  bool any = false;
  if (s.contains("swap")) {
    const json& w = s["swap"];
    any = true;
    h << "<p class=\"event\">Live gain swap at t = " << fmt(w.value("at_s", json()), 3)
      << " s (tick " << w.value("activation_tick", 0) << "), "
      << (w.value("bumpless", false) ? "bumpless" : "without bumpless transfer")
      << (w.value("forced", false) ? ", forced past the stability checks" : "")
      << ", new gains from " << html_escape(w.value("source", "")) << ".</p>\n";
  }
  for (const char* key : {"faults", "fault_events", "drives", "unpublished_versions"}) {
    if (!s.contains(key) || s[key].empty()) continue;
    any = true;
    h << "<h3>" << key << "</h3><pre>" << html_escape(s[key].dump(1)) << "</pre>\n";
  }
  if (!any) h << "<p>None recorded in this run.</p>\n";
}

void plots_section(std::ostream& h, const fs::path& dir, const std::vector<std::string>& plots) {
  h << "<h2>Plots</h2>\n";
  if (plots.empty()) h << "<p>No plots (--no-plots, or no python3/matplotlib).</p>\n";
  for (const auto& p : plots)
    h << "<figure><img class=\"plot\" alt=\"" << html_escape(p) << "\" src=\"data:image/png;base64,"
      << base64_encode(read_file(dir / p)) << "\"><figcaption>" << html_escape(p)
      << "</figcaption></figure>\n";
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string base64_encode(const std::string& bytes) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t left = bytes.size() - i;
    std::uint32_t v = static_cast<unsigned char>(bytes[i]) << 16;
    if (left > 1) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    if (left > 2) v |= static_cast<unsigned char>(bytes[i + 2]);
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += left > 1 ? kDigits[(v >> 6) & 63] : '=';
    out += left > 2 ? kDigits[v & 63] : '=';
  }
  return out;
}

void write_report_html(const fs::path& dir, const json& s, const std::vector<std::string>& plots) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>jointnet run: "
    << html_escape(s.value("experiment", "")) << "</title>\n"
    << kStyle << "</head>\n<body>\n";
  run_section(h, s);
  checks_section(h, s);
  joints_section(h, s);
  gains_section(h, dir, s);
  events_section(h, s);
  plots_section(h, dir, plots);
  h << "<p><small>Files beside this page: summary.json (every figure), trace.csv (per tick, per "
       "joint), report.md, logs/.</small></p>\n"
    << kLoadScript << "</body></html>\n";
  const fs::path path = dir / "report.html";
  std::ofstream out(path, std::ios::binary);
  out << h.str();
  if (!out) throw Error(ExitCode::kError, path.string() + ": write failed");
}

}  // namespace jointnet::deploy
