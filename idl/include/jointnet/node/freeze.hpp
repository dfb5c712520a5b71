#pragma once
/// A node process stopped (SIGSTOP, a debugger, a paused VM or container, a starved scheduler)
/// for longer than its DDS participant lease is dropped by its peers, while it, on waking, reads
/// their queued announcements and keeps them: the two sides disagree on the match, and Fast DDS
/// 2.9 does not exchange the endpoints again (eProsima/Fast-DDS#155 and #457). A new participant
/// is a new peer to everyone and is matched afresh, so a node whose loop sees such a gap
/// re-creates its participant and endpoints (the agent's and the plant's `Shell`).

#include <cstdint>

#include "jointnet/node/log.hpp"

namespace jointnet::node {

/// True, with a warning naming the gap and the lease, when `gap_ns` (the time since the loop's
/// previous turn) is longer than `lease_ns` (> 0; 0 means an infinite lease): the caller then
/// re-creates its participant.
inline bool frozen_past_lease(std::int64_t gap_ns, std::int64_t lease_ns, const Logger& log) {
  if (lease_ns <= 0 || gap_ns <= lease_ns) return false;
  log.warn(
      "this process was frozen for %lld ms, longer than its participant lease (%lld ms): its "
      "peers have dropped it; re-creating its DDS participant so that they match it again",
      static_cast<long long>(gap_ns / 1'000'000), static_cast<long long>(lease_ns / 1'000'000));
  return true;
}

}  // namespace jointnet::node
