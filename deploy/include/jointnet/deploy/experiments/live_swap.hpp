#pragma once
/// `jointnet swap`: check a new gain set and swap it into the running system, as a client of the
/// designer node (the coordinator of the versioned stage / commit / abort protocol; see
/// agents/README.md). Optionally repeated on one participant, alternating two sets (benchmarks,
/// gain schedules).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "jointnet/dds/samples.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/options.hpp"

namespace jointnet::deploy {

/// What `jointnet swap` takes.
struct LiveSwapOptions {
  std::string robot;            ///< robot YAML
  designer::GainSource source;  ///< the new set
  std::string bounds;           ///< "Kp,Kd,Kpm,Kdm,Kz" max |gain|; empty: the defaults
  bool no_bumpless = false;
  bool force = false;
  std::uint32_t lead_ticks = 0;        ///< 0: the designer's default
  std::uint64_t activation_tick = 0;   ///< 0: the loop's tick + the lead
  std::uint32_t stage_timeout_ms = 0;  ///< 0: the designer's default
  int discovery_timeout_ms = 10000;
  int timeout_ms = 15000;
  node::NodeOptions node;      ///< domain, QoS file, profile of the client's participant
  std::string gains_out;       ///< also save the new set here
  int repeat = 1;              ///< swaps to run, alternating the set and alternate_with
  std::string alternate_with;  ///< the second set of a repeated swap (a gains file)
  int interval_ms = 500;       ///< pause between repeated swaps (ms)
};

/// One swap request and the designer node's answer (CLOCK_MONOTONIC ns).
struct LiveSwapAttempt {
  int index = 0;  ///< 0-based
  dds::SwapReplySample reply;
  std::int64_t start_ns = 0;  ///< the attempt began (the first: when the command started)
  std::int64_t send_ns = 0;   ///< the request was written (after discovery)
  std::int64_t reply_ns = 0;  ///< the reply arrived
};

/// What a live swap did.
struct LiveSwapResult {
  std::string refusal;        ///< the local check's refusal (nothing sent); empty if none
  std::string check_message;  ///< the local check's verdict
  std::int64_t loaded_ns = 0, checked_ns = 0, participant_ns = 0;
  /// Discovery of the designer node by the client's participant (CLOCK_MONOTONIC ns; 0: not
  /// seen): its participant (SPDP) and the request / reply endpoints (SEDP).
  std::int64_t designer_pdp_ns = 0, request_matched_ns = 0, reply_matched_ns = 0;
  std::vector<LiveSwapAttempt> attempts;
  ExitCode exit_code = ExitCode::kOk;  ///< the worst outcome's swap_exit_code, kSwapRefused
};

/// Loads or designs the set (before any DDS thread: a design forks CSDP), checks it locally
/// (shape, values, bounds, the new closed loop on the designer's linear model), then sends
/// `repeat` requests on one participant, calling `on_attempt` after each reply (with the result
/// so far). `start_ns`:
/// CLOCK_MONOTONIC ns when the command started. Throws ConfigError on bad options or files,
/// jointnet::Error when no designer node answers.
LiveSwapResult run_live_swap(
    const LiveSwapOptions& options, std::int64_t start_ns,
    const std::function<void(const LiveSwapAttempt&, const LiveSwapResult&)>& on_attempt = {});

/// The machine-readable line of an attempt: "swap_result outcome=… version=… activation_tick=…
/// start_ns=… [loaded_ns=… checked_ns=… participant_ns=… designer_pdp_ns=… request_matched_ns=…
/// reply_matched_ns=… (the first)] send_ns=… commit_ns=… reply_ns=…".
std::string swap_result_line(const LiveSwapAttempt& attempt, const LiveSwapResult& result);

}  // namespace jointnet::deploy
