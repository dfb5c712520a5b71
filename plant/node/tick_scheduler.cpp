#include "tick_scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "jointnet/error.hpp"
#include "jointnet/text.hpp"

namespace jointnet::plant {

namespace {

void require_positive(long long v, const char* field) {
  if (v <= 0)
    throw ConfigError(std::string("tick scheduler: ") + field + " = " + std::to_string(v) +
                      ": expected > 0");
}

/// `v` is empty or has n finite entries (each > 0 if `positive`).
void require_per_joint(const std::vector<double>& v, std::size_t n, const char* field,
                       bool positive) {
  if (v.empty()) return;
  if (v.size() != n)
    throw ConfigError(std::string("tick scheduler: ") + field + " has " + std::to_string(v.size()) +
                      " entries, expected one per joint (" + std::to_string(n) + ")");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]) || (positive && v[i] <= 0.0))
      throw ConfigError(std::string("tick scheduler: ") + field + "[" + std::to_string(i) +
                        "] = " + format_number(v[i]) +
                        (positive ? ": expected a finite value > 0" : ": expected a finite value"));
}

}  // namespace

const char* to_string(CommandVerdict verdict) noexcept {
  switch (verdict) {
    case CommandVerdict::kApply:
      return "apply";
    case CommandVerdict::kForeign:
      return "foreign";
    case CommandVerdict::kStale:
      return "stale";
    case CommandVerdict::kDuplicate:
      return "duplicate";
    case CommandVerdict::kFuture:
      return "future";
    case CommandVerdict::kBadValue:
      return "bad_value";
    case CommandVerdict::kSafeHeld:
      return "safe_held";
  }
  return "unknown";
}

SafeLawSpec parse_safe_law(const std::string& text) {
  SafeLawSpec s;
  if (text == "zero") return s;
  const std::string prefix = "damping:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string number = text.substr(prefix.size());
    char* end = nullptr;
    const double kdm = std::strtod(number.c_str(), &end);
    if (!number.empty() && end != nullptr && *end == '\0' && std::isfinite(kdm) && kdm >= 0.0) {
      s.law = SafeLaw::kDamping;
      s.damping_v_s_per_rad = kdm;
      return s;
    }
  }
  throw ConfigError("--safe-law '" + text +
                    "': expected zero or damping:KDM with KDM a finite number >= 0 (V s/rad), "
                    "e.g. damping:0.5");
}

std::string describe(const SafeLawSpec& spec) {
  return spec.law == SafeLaw::kZero ? std::string("zero")
                                    : "damping:" + exact_number(spec.damping_v_s_per_rad);
}

const char* to_string(DriveEvent::Kind kind) noexcept {
  switch (kind) {
    case DriveEvent::Kind::kSafe:
      return "safe";
    case DriveEvent::Kind::kResumed:
      return "resumed";
    case DriveEvent::Kind::kDeadlineMissed:
      return "deadline_missed";
    case DriveEvent::Kind::kWriterLost:
      return "writer_lost";
  }
  return "unknown";
}

TickScheduler::TickScheduler(const TickSchedulerOptions& o) : o_(o) {
  require_positive(o.joints, "joints");
  if (o.ticks == 0) throw ConfigError("tick scheduler: ticks = 0: expected > 0");
  require_positive(o.period_ns, "period_ns");
  require_positive(o.lockstep_timeout_ns, "lockstep_timeout_ns");
  require_positive(o.watchdog_ns, "watchdog_ns");
  const auto n = static_cast<std::size_t>(o.joints);
  if (!std::isfinite(o.damping_v_s_per_rad) || o.damping_v_s_per_rad < 0.0)
    throw ConfigError("tick scheduler: damping_v_s_per_rad = " +
                      format_number(o.damping_v_s_per_rad) + ": expected a finite value >= 0");
  require_per_joint(o.voltage_limit_v, n, "voltage_limit_v", true);
  require_per_joint(o.initial_u, n, "initial_u", false);
  if (o.safe_law == SafeLaw::kDamping && o.voltage_limit_v.empty())
    throw ConfigError("tick scheduler: the damping safe law needs voltage_limit_v (one per joint)");
  got_.assign(n, false);
  last_applied_.assign(n, -1);
  missed_.assign(n, 0);
  missing_.assign(n, 0);
  applied_u_ = o.initial_u.empty() ? std::vector<double>(n, 0.0) : o.initial_u;
  drive_.assign(n, dds::DriveState::kOk);
  fed_ns_.assign(n, 0);
  fed_tick_.assign(n, 0);
  watchdog_ticks_ = o.period_ns > 0 ? o.watchdog_ns / o.period_ns : 0;
  seen_ns_.assign(n, 0);
  for (auto* v : {&trips_, &safe_ticks_, &refused_, &deadline_misses_, &writers_lost_})
    v->assign(n, 0);
  missed_reported_.assign(n, false);
  events_.assign(kMaxDriveEvents, DriveEvent{});
  physics_ns_.assign(static_cast<std::size_t>(o.ticks), 0);
  publish_ns_.assign(static_cast<std::size_t>(o.ticks), 0);
  wall_ns_.assign(static_cast<std::size_t>(o.ticks), 0);
}

void TickScheduler::start(std::int64_t now_ns) noexcept {
  if (o_.mode != PlantMode::kRealtime) return;
  start_ns_ = now_ns + 2 * o_.period_ns;
  std::fill(fed_ns_.begin(), fed_ns_.end(), start_ns_);
}

std::int64_t TickScheduler::tick_start_ns(std::uint64_t k) const noexcept {
  return start_ns_ + static_cast<std::int64_t>(k) * o_.period_ns;
}

std::uint64_t TickScheduler::begin_tick(std::int64_t now_ns) noexcept {
  k_ = c_.ticks_done;
  begin_ns_ = now_ns;
  std::fill(got_.begin(), got_.end(), false);
  pending_ = o_.joints;
  if (o_.mode == PlantMode::kLockstep) {
    deadline_ns_ = now_ns + o_.lockstep_timeout_ns;
  } else {
    const std::int64_t ideal = tick_start_ns(k_);
    const std::int64_t lateness = now_ns - ideal;
    c_.max_start_lateness_ns = std::max(c_.max_start_lateness_ns, lateness);
    if (lateness >= o_.period_ns) ++c_.overruns;
    deadline_ns_ = ideal + o_.period_ns;
  }
  return k_;
}

void TickScheduler::event(DriveEvent::Kind kind, std::size_t i, std::int64_t at_ns,
                          double u) noexcept {
  // Deadline misses fill at most half of the buffer: on a loaded machine they come by the hundred
  // and would otherwise push the safe and resumed events, which say what the drive did, out.
  const bool miss = kind == DriveEvent::Kind::kDeadlineMissed;
  if (n_events_ >= events_.size() || (miss && n_miss_events_ >= kMaxDeadlineMissEvents)) {
    ++c_.drive_events_dropped;
    return;
  }
  if (miss) ++n_miss_events_;
  DriveEvent& e = events_[n_events_++];
  e.kind = kind;
  e.joint = static_cast<std::uint16_t>(i + 1);
  e.tick = k_;
  e.at_ns = at_ns;
  e.last_command_ns = seen_ns_[i];
  e.u_v = u;
}

double TickScheduler::safe_voltage(std::size_t i, double thetad) const noexcept {
  if (o_.safe_law == SafeLaw::kZero || !std::isfinite(thetad)) return 0.0;
  const double vmax = o_.voltage_limit_v[i];
  return std::clamp(-o_.damping_v_s_per_rad * thetad, -vmax, vmax);
}

DriveUpdate TickScheduler::update_drives(std::int64_t now_ns,
                                         std::span<const double> thetad) noexcept {
  DriveUpdate u;
  if (o_.mode != PlantMode::kRealtime) return u;
  for (std::size_t i = 0; i < drive_.size(); ++i) {
    const double v = i < thetad.size() ? thetad[i] : 0.0;
    if (drive_[i] == dds::DriveState::kOk) {
      const bool fed_in_time = now_ns - fed_ns_[i] <= o_.watchdog_ns;
      const bool fed_in_ticks = static_cast<std::int64_t>(k_) - fed_tick_[i] <= watchdog_ticks_;
      if (fed_in_time && fed_in_ticks) continue;
      drive_[i] = dds::DriveState::kSafe;
      ++trips_[i];
      ++u.went_safe;
      applied_u_[i] = safe_voltage(i, v);
      event(DriveEvent::Kind::kSafe, i, now_ns, applied_u_[i]);
    } else {
      applied_u_[i] = safe_voltage(i, v);
    }
    ++safe_ticks_[i];
    ++u.safe;
  }
  if (u.safe == o_.joints) ++c_.all_safe_ticks;
  return u;
}

void TickScheduler::on_command_health(std::uint16_t joint, std::uint64_t deadline_misses,
                                      std::int64_t deadline_miss_ns, std::uint64_t writers_lost,
                                      std::int64_t writer_lost_ns) noexcept {
  if (joint < 1 || joint > o_.joints) return;
  const std::size_t i = joint - 1u;
  if (deadline_misses != deadline_misses_[i]) {
    deadline_misses_[i] = deadline_misses;
    if (!missed_reported_[i] && seen_ns_[i] != 0) {
      missed_reported_[i] = true;
      event(DriveEvent::Kind::kDeadlineMissed, i, deadline_miss_ns, applied_u_[i]);
    }
  }
  if (writers_lost != writers_lost_[i]) {
    writers_lost_[i] = writers_lost;
    event(DriveEvent::Kind::kWriterLost, i, writer_lost_ns, applied_u_[i]);
  }
}

CommandAction TickScheduler::drop(CommandVerdict verdict, int joint) noexcept {
  CommandAction a;
  a.verdict = verdict;
  a.joint = joint;
  if (joint >= 0 && verdict != CommandVerdict::kSafeHeld)
    ++refused_[static_cast<std::size_t>(joint)];
  switch (verdict) {
    case CommandVerdict::kForeign:
      ++c_.foreign;
      return a;
    case CommandVerdict::kBadValue:
      ++c_.bad_value;
      return a;
    case CommandVerdict::kSafeHeld:
      ++c_.safe_held;
      return a;
    default:
      break;
  }
  ++c_.stale;
  if (verdict == CommandVerdict::kDuplicate) ++c_.duplicates;
  if (verdict == CommandVerdict::kFuture) ++c_.future;
  return a;
}

CommandAction TickScheduler::apply(const dds::CommandSample& c, int i) noexcept {
  CommandAction a;
  a.verdict = CommandVerdict::kApply;
  a.joint = i;
  a.u = c.u;
  applied_u_[static_cast<std::size_t>(i)] = c.u;
  return a;
}

CommandAction TickScheduler::on_command(const dds::CommandSample& c, std::uint16_t topic_joint,
                                        std::int64_t receive_ns) noexcept {
  if (c.joint_id != topic_joint || c.joint_id < 1 || c.joint_id > o_.joints) {
    if (topic_joint >= 1 && topic_joint <= o_.joints) ++refused_[topic_joint - 1u];
    return drop(CommandVerdict::kForeign, -1);
  }
  const int i = c.joint_id - 1;
  const auto iz = static_cast<std::size_t>(i);
  seen_ns_[iz] = std::max(seen_ns_[iz], receive_ns);
  missed_reported_[iz] = false;
  // NaN fails the comparison too.
  if (!(std::abs(c.u) <= o_.max_abs_u_v)) return drop(CommandVerdict::kBadValue, i);
  return o_.mode == PlantMode::kLockstep ? lockstep_command(c, i)
                                         : realtime_command(c, i, receive_ns);
}

CommandAction TickScheduler::lockstep_command(const dds::CommandSample& c, int i) noexcept {
  const auto iz = static_cast<std::size_t>(i);
  if (c.tick < k_) return drop(CommandVerdict::kStale, i);
  if (c.tick > k_) return drop(CommandVerdict::kFuture, i);
  if (got_[iz]) return drop(CommandVerdict::kDuplicate, i);
  got_[iz] = true;
  --pending_;
  return apply(c, i);
}

CommandAction TickScheduler::realtime_command(const dds::CommandSample& c, int i,
                                              std::int64_t receive_ns) noexcept {
  const auto iz = static_cast<std::size_t>(i);
  if (c.tick > k_) return drop(CommandVerdict::kFuture, i);
  if (static_cast<std::int64_t>(c.tick) <= last_applied_[iz])
    return drop(CommandVerdict::kStale, i);
  const std::uint64_t late = k_ - c.tick;
  last_applied_[iz] = static_cast<std::int64_t>(c.tick);
  if (late == 0) {
    got_[iz] = true;
    --pending_;
  }
  const bool with_gains = (c.flags & dds::kCommandNoGains) == 0;
  const bool safe = drive_[iz] == dds::DriveState::kSafe;
  if (!with_gains && safe) return drop(CommandVerdict::kSafeHeld, i);
  if (late > 0) ++c_.late_applied;
  CommandAction a = apply(c, i);
  a.offset_s = static_cast<double>(receive_ns - tick_start_ns(k_)) * 1e-9;
  a.ticks_late = late;
  if (!with_gains) return a;
  fed_ns_[iz] = std::max(fed_ns_[iz], receive_ns);
  fed_tick_[iz] = static_cast<std::int64_t>(k_);  // the plant's tick when it arrived
  if (safe) {
    drive_[iz] = dds::DriveState::kOk;
    a.ends_safe = true;
    event(DriveEvent::Kind::kResumed, iz, receive_ns, c.u);
  }
  return a;
}

TickState TickScheduler::poll(std::int64_t now_ns) const noexcept {
  if (pending_ == 0) return TickState::kComplete;
  if (now_ns < deadline_ns_) return TickState::kWaiting;
  return o_.mode == PlantMode::kLockstep ? TickState::kTimeout : TickState::kSampleOver;
}

std::span<const std::uint16_t> TickScheduler::missing_joints() noexcept {
  std::size_t m = 0;
  for (std::size_t i = 0; i < got_.size(); ++i)
    if (!got_[i]) missing_[m++] = static_cast<std::uint16_t>(i + 1);
  return {missing_.data(), m};
}

SampleEnd TickScheduler::close_sample() noexcept {
  SampleEnd e;
  if (o_.mode != PlantMode::kRealtime) return e;
  for (std::size_t i = 0; i < got_.size(); ++i)
    if (!got_[i]) ++missed_[i];
  e.missed = pending_;
  return e;
}

void TickScheduler::complete_tick(std::int64_t now_ns) noexcept {
  if (k_ < wall_ns_.size()) wall_ns_[k_] = now_ns - begin_ns_;
  c_.ticks_done = k_ + 1;
}

void TickScheduler::add_physics_ns(std::int64_t ns) noexcept {
  if (k_ < physics_ns_.size()) physics_ns_[k_] += ns;
}

void TickScheduler::set_publish_ns(std::int64_t ns) noexcept {
  if (k_ < publish_ns_.size()) publish_ns_[k_] = ns;
}

std::uint64_t TickScheduler::missed_total() const noexcept {
  std::uint64_t sum = 0;
  for (auto m : missed_) sum += m;
  return sum;
}

}  // namespace jointnet::plant
