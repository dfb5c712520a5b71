#pragma once
/// The client side of a live gain swap (issue 5): sends one SwapRequest to the designer node and
/// waits for its SwapReply. Used by `jointnet swap` and by `jointnet run --swap-at` (on the
/// launcher's participant). Not real-time code. Header-only (the DDS endpoints are templates).
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "jointnet/dds/participant.hpp"

namespace jointnet::runtime {

/// A request id unlikely to collide between clients: the pid in the high bits, a counter below.
inline std::uint32_t new_swap_request_id() {
  static std::uint32_t counter = 0;
  return (static_cast<std::uint32_t>(::getpid()) << 12) ^ (++counter & 0xfffu);
}

/// Sends `request` on `participant` and returns the designer node's reply.
///   discovery_timeout  how long to wait for the designer node's request reader and reply writer
///   reply_timeout      how long to wait for the reply after sending (stage timeout + lead +
///                      confirmation should fit in it)
/// Throws std::runtime_error naming the domain when no designer node is discovered, when DDS
/// refuses the request, or when no reply arrives in time (the swap may then still complete:
/// check the agents' status).
inline dds::SwapReplySample request_swap(dds::Participant& participant,
                                         const dds::SwapRequestSample& request,
                                         std::chrono::milliseconds discovery_timeout,
                                         std::chrono::milliseconds reply_timeout) {
  dds::Reader<dds::SwapReplyTopic> replies(participant);
  dds::Writer<dds::SwapRequestTopic> requests(participant);
  const auto deadline = std::chrono::steady_clock::now() + discovery_timeout;
  const auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    std::chrono::duration_cast<std::chrono::milliseconds>(
                        deadline - std::chrono::steady_clock::now()));
  };
  if (!requests.wait_for_matched(1, left()) || !replies.wait_for_matched(1, left()))
    throw std::runtime_error("no designer node found on DDS domain " +
                             std::to_string(participant.domain()) + " within " +
                             std::to_string(discovery_timeout.count()) +
                             " ms (is `jointnet designer` running on this domain?)");
  if (!requests.write(request)) throw std::runtime_error("DDS refused the swap request");
  const auto reply_deadline = std::chrono::steady_clock::now() + reply_timeout;
  dds::Received<dds::SwapReplySample> r;
  for (;;) {
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
        reply_deadline - std::chrono::steady_clock::now());
    if (wait.count() <= 0 || !replies.take_wait(r, wait))
      throw std::runtime_error("no reply from the designer node within " +
                               std::to_string(reply_timeout.count()) + " ms to swap request " +
                               std::to_string(request.request_id) +
                               " (the swap may still complete: check the agents' status)");
    if (r.value.request_id == request.request_id) return r.value;  // others are other clients'
  }
}

}  // namespace jointnet::runtime
