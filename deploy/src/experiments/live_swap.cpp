#include "jointnet/deploy/experiments/live_swap.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <optional>
#include <string>
#include <thread>

#include "jointnet/deploy/experiments/swap.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/swap/checks.hpp"
#include "jointnet/designer/swap/client.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::deploy {
namespace {

namespace jd = jointnet::designer;

dds::SwapRequestSample request_for(const LiveSwapOptions& o, int n, const std::vector<double>& k,
                                   const jd::SwapBounds& bounds, std::int64_t start_ns) {
  dds::SwapRequestSample req;
  req.request_id = jd::new_swap_request_id();
  req.num_joints = static_cast<std::uint16_t>(n);
  req.k = k;
  if (!o.bounds.empty()) req.bounds.assign(bounds.max_abs.begin(), bounds.max_abs.end());
  req.bumpless = !o.no_bumpless;
  req.force = o.force;
  req.lead_ticks = o.lead_ticks;
  req.activation_tick = o.activation_tick;
  req.stage_timeout_ms = o.stage_timeout_ms;
  req.client_start_ns = start_ns;
  return req;
}

/// The two sets of the swaps (the second empty unless alternating), checked locally.
struct Sets {
  std::vector<double> k, k_alt;
  jd::SwapBounds bounds;
};

/// The new set, loaded or designed, and its local check (shape, values, bounds and the new closed
/// loop on the designer's linear model; the designer node checks again, with the running set).
struct Prepared {
  std::vector<double> k;
  bool accepted = false;
  std::string message;
  std::int64_t loaded_ns = 0, checked_ns = 0;
};

Prepared prepare(const LiveSwapOptions& o, const plant::RobotModel& robot,
                 const jd::SwapBounds& bounds) {
  const jd::GainSet set = jd::gain_set_for(robot, o.robot, o.source);
  if (!o.gains_out.empty()) jd::write_gains_yaml(o.gains_out, set);
  Prepared p;
  p.k = jd::flatten(set);
  const auto model =
      jd::augmented_model_for(robot, jd::load_design_weights(o.robot, robot.num_joints()));
  p.loaded_ns = dds::monotonic_ns();
  const jd::SwapCheck check = jd::check_swap(model, p.k, {}, bounds, o.force);
  p.checked_ns = dds::monotonic_ns();
  p.accepted = check.accepted;
  p.message = check.message;
  return p;
}

// The child's answer on the pipe: a kind byte, then for kOk the Prepared fields, else an error
// (ExitCode, the library's code for a SolverError, the message).
enum class Answer : std::uint8_t { kOk, kError, kConfigError, kSolverError };

void put(std::string& out, const void* data, std::size_t n) {
  out.append(static_cast<const char*>(data), n);
}
template <typename T>
void put(std::string& out, T v) {
  put(out, &v, sizeof v);
}
void put_string(std::string& out, const std::string& s) {
  put(out, static_cast<std::uint64_t>(s.size()));
  out += s;
}

/// Reads what put() wrote; throws jointnet::Error if the answer is cut short.
class AnswerReader {
 public:
  explicit AnswerReader(std::string data) : data_(std::move(data)) {}
  template <typename T>
  T get() {
    T v{};
    take(&v, sizeof v);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    if (n > data_.size() - at_) fail();
    std::string s = data_.substr(at_, n);
    at_ += n;
    return s;
  }

 private:
  void take(void* v, std::size_t n) {
    if (n > data_.size() - at_) fail();
    std::memcpy(v, data_.data() + at_, n);
    at_ += n;
  }
  [[noreturn]] static void fail() {
    throw Error(ExitCode::kError, "jointnet swap: the design process's answer was cut short");
  }
  std::string data_;
  std::size_t at_ = 0;
};

/// prepare() in a child process, forked before any DDS thread exists, so that a design (tens of
/// ms: CSDP or structured-H2) runs while this process creates its participant and discovers the
/// designer node (issue 14, target 4: `jointnet swap --set`). get() waits for it and returns its
/// result, or throws the error it threw (same type, exit code and message).
class PreparedInChild {
 public:
  PreparedInChild(const LiveSwapOptions& o, const plant::RobotModel& robot,
                  const jd::SwapBounds& bounds) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0)
      throw Error(ExitCode::kError, std::string("jointnet swap: pipe: ") + std::strerror(errno));
    pid_ = ::fork();
    if (pid_ < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      throw Error(ExitCode::kError, std::string("jointnet swap: fork: ") + std::strerror(errno));
    }
    if (pid_ == 0) {
      ::close(fds[0]);
      std::string out;
      try {
        const Prepared p = prepare(o, robot, bounds);
        put(out, Answer::kOk);
        put(out, static_cast<std::uint64_t>(p.k.size()));
        put(out, p.k.data(), p.k.size() * sizeof(double));
        put(out, static_cast<std::uint8_t>(p.accepted));
        put_string(out, p.message);
        put(out, p.loaded_ns);
        put(out, p.checked_ns);
      } catch (const SolverError& e) {
        out.clear();
        put(out, Answer::kSolverError);
        put(out, e.code());
        put_string(out, e.what());
      } catch (const ConfigError& e) {
        out.clear();
        put(out, Answer::kConfigError);
        put_string(out, e.what());
      } catch (const Error& e) {
        out.clear();
        put(out, Answer::kError);
        put(out, to_int(e.exit_code()));
        put_string(out, e.what());
      } catch (const std::exception& e) {
        out.clear();
        put(out, Answer::kError);
        put(out, to_int(ExitCode::kError));
        put_string(out, e.what());
      }
      std::size_t done = 0;
      while (done < out.size()) {
        const ssize_t w = ::write(fds[1], out.data() + done, out.size() - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) ::_exit(1);
        done += static_cast<std::size_t>(w);
      }
      ::_exit(0);  // no atexit handlers or static destructors of the parent's state
    }
    ::close(fds[1]);
    fd_ = fds[0];
  }
  ~PreparedInChild() {
    if (fd_ >= 0) ::close(fd_);
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  PreparedInChild(const PreparedInChild&) = delete;
  PreparedInChild& operator=(const PreparedInChild&) = delete;

  Prepared get() {
    std::string data;
    char buf[4096];
    for (;;) {
      const ssize_t r = ::read(fd_, buf, sizeof buf);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      data.append(buf, static_cast<std::size_t>(r));
    }
    ::close(fd_);
    fd_ = -1;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    if (data.empty())
      throw Error(
          ExitCode::kError,
          "jointnet swap: the design process ended without an answer (" +
              std::string(WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                              : "status " + std::to_string(WEXITSTATUS(status))) +
              ")");
    AnswerReader in(std::move(data));
    switch (in.get<Answer>()) {
      case Answer::kOk: {
        Prepared p;
        p.k.resize(in.get<std::uint64_t>());
        for (double& v : p.k) v = in.get<double>();
        p.accepted = in.get<std::uint8_t>() != 0;
        p.message = in.get_string();
        p.loaded_ns = in.get<std::int64_t>();
        p.checked_ns = in.get<std::int64_t>();
        return p;
      }
      case Answer::kSolverError: {
        const int code = in.get<int>();
        throw SolverError(in.get_string(), code);
      }
      case Answer::kConfigError:
        throw ConfigError(in.get_string());
      case Answer::kError: {
        const auto code = static_cast<ExitCode>(in.get<int>());
        throw Error(code, in.get_string());
      }
    }
    throw Error(ExitCode::kError, "jointnet swap: the design process's answer is unreadable");
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
};

}  // namespace

LiveSwapResult run_live_swap(
    const LiveSwapOptions& o, std::int64_t start_ns,
    const std::function<void(const LiveSwapAttempt&, const LiveSwapResult&)>& on_attempt) {
  if (o.source.gains_file.empty() && o.source.weights_file.empty() && o.source.set.empty() &&
      o.source.design.is_default())
    throw ConfigError(
        "give the new gains with --gains FILE, --weights FILE, --set KEY=VALUES or --method "
        "structured-h2");
  if (o.repeat > 1 && o.alternate_with.empty())
    throw ConfigError("--repeat " + std::to_string(o.repeat) + " needs --alternate-with FILE");
  const auto robot = plant::RobotModel::load(o.robot);
  const int n = robot.num_joints();
  LiveSwapResult result;
  Sets sets{{}, {}, o.bounds.empty() ? jd::SwapBounds{} : jd::parse_swap_bounds(o.bounds)};
  // 1. The new set and its local check (shape, values, bounds and the new closed loop on the
  //    designer's linear model; the designer node checks again, with the running set for the
  //    one-joint-late sets). A gains file is read here; a design runs in a child process forked
  //    now, before any DDS thread exists (CSDP forks too), while this process creates its
  //    participant and discovers the designer node (2.): their times overlap.
  const bool designs = o.source.gains_file.empty() && !o.design_before_discovery;
  std::optional<PreparedInChild> child;
  std::optional<Prepared> prepared;
  if (designs)
    child.emplace(o, robot, sets.bounds);
  else
    prepared = prepare(o, robot, sets.bounds);
  // 2. The participant (the swap client's profile, found by the designer node's announcements;
  //    see the QoS file), unless --profile names another; jointnet_default if the QoS file lacks
  //    it.
  dds::ParticipantOptions po = o.node.participant("jointnet-swap", jd::kSwapClientProfile);
  if (o.node.profile.empty()) po.fallback_profile = dds::kDefaultParticipantProfile;
  dds::Participant participant(po);
  result.participant_ns = dds::monotonic_ns();
  jd::SwapClient client(participant);
  if (child) prepared = child->get();
  sets.k = prepared->k;
  result.loaded_ns = prepared->loaded_ns;
  result.checked_ns = prepared->checked_ns;
  result.check_message = prepared->message;
  if (!prepared->accepted) {
    result.refusal = "refused: " + prepared->message;
    result.exit_code = ExitCode::kSwapRefused;
    return result;
  }
  if (!o.alternate_with.empty()) {
    sets.k_alt = jd::flatten(jd::gain_set_for(robot, o.robot, {o.alternate_with, "", ""}));
    const auto model = jd::augmented_model_for(robot, jd::load_design_weights(o.robot, n));
    const jd::SwapCheck c2 = jd::check_swap(model, sets.k_alt, {}, sets.bounds, o.force);
    if (!c2.accepted) {
      result.refusal = "--alternate-with " + o.alternate_with + ": refused: " + c2.message;
      result.exit_code = ExitCode::kSwapRefused;
      return result;
    }
  }
  // 3. The requests (one, or `repeat` alternating with the second set, on one participant).
  for (int i = 0; i < o.repeat; ++i) {
    LiveSwapAttempt a;
    a.index = i;
    a.start_ns = i == 0 ? start_ns : dds::monotonic_ns();
    a.reply =
        client.request(request_for(o, n, i % 2 == 0 ? sets.k : sets.k_alt, sets.bounds, a.start_ns),
                       std::chrono::milliseconds(o.discovery_timeout_ms),
                       std::chrono::milliseconds(o.timeout_ms), &a.send_ns);
    a.reply_ns = dds::monotonic_ns();
    if (i == 0) {
      const jd::SwapDiscovery d = client.discovery();
      result.designer_pdp_ns = d.designer_participant_ns;
      result.request_matched_ns = d.request_matched_ns;
      result.reply_matched_ns = d.reply_matched_ns;
    }
    result.exit_code = std::max(result.exit_code, swap_exit_code(a.reply.outcome),
                                [](ExitCode x, ExitCode y) { return to_int(x) < to_int(y); });
    result.attempts.push_back(a);
    if (on_attempt) on_attempt(a, result);
    if (i + 1 < o.repeat) std::this_thread::sleep_for(std::chrono::milliseconds(o.interval_ms));
  }
  return result;
}

std::string swap_result_line(const LiveSwapAttempt& a, const LiveSwapResult& r) {
  std::string s = "swap_result outcome=" + std::string(dds::to_string(a.reply.outcome)) +
                  " version=" + std::to_string(a.reply.version) +
                  " activation_tick=" + std::to_string(a.reply.activation_tick) +
                  " start_ns=" + std::to_string(a.start_ns);
  if (a.index == 0)
    s += " loaded_ns=" + std::to_string(r.loaded_ns) +
         " checked_ns=" + std::to_string(r.checked_ns) +
         " participant_ns=" + std::to_string(r.participant_ns) +
         " designer_pdp_ns=" + std::to_string(r.designer_pdp_ns) +
         " request_matched_ns=" + std::to_string(r.request_matched_ns) +
         " reply_matched_ns=" + std::to_string(r.reply_matched_ns);
  return s + " send_ns=" + std::to_string(a.send_ns) +
         " commit_ns=" + std::to_string(a.reply.commit_ns) +
         " reply_ns=" + std::to_string(a.reply_ns);
}

}  // namespace jointnet::deploy
