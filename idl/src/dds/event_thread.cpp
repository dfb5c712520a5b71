#include "jointnet/dds/event_thread.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace jointnet::dds {

namespace {

constexpr unsigned long kFutexWaitBitset = 9;  // FUTEX_WAIT_BITSET (linux/futex.h)
constexpr unsigned long kFutexPrivate = 128;   // FUTEX_PRIVATE_FLAG
constexpr unsigned long kFutexCmdMask = 0x7f;  // ~(FUTEX_PRIVATE_FLAG | FUTEX_CLOCK_REALTIME)

}  // namespace

std::string EventThreadReport::describe() const {
  std::ostringstream os;
  os << "DDS event thread";
  if (tids.empty()) {
    os << ": left alone (" << note << ")";
    return os.str();
  }
  for (std::size_t i = 0; i < tids.size(); ++i) os << (i == 0 ? " " : ", ") << tids[i];
  os << ": nice " << kLoweredEventThreadNice;
  if (!note.empty()) os << " (" << note << ")";
  return os.str();
}

std::vector<pid_t> process_threads() {
  std::vector<pid_t> tids;
  std::error_code ec;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    char* stop = nullptr;
    const long tid = std::strtol(name.c_str(), &stop, 10);
    if (stop != name.c_str() && *stop == '\0' && tid > 0) tids.push_back(static_cast<pid_t>(tid));
  }
  std::sort(tids.begin(), tids.end());
  return tids;
}

bool in_timed_private_futex_wait(pid_t tid) {
  // "NR arg1 .. arg6 sp pc" while blocked in a system call; "running" or "-1 sp pc" otherwise.
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/syscall");
  std::string nr;
  if (!(in >> nr) || nr != std::to_string(SYS_futex)) return false;
  unsigned long args[4] = {};
  for (unsigned long& a : args) {
    std::string text;
    if (!(in >> text)) return false;
    a = std::strtoul(text.c_str(), nullptr, 16);  // "0x89"
  }
  const unsigned long op = args[1], timeout = args[3];
  return (op & kFutexCmdMask) == kFutexWaitBitset && (op & kFutexPrivate) != 0 && timeout != 0;
}

EventThreadReport lower_event_threads(const std::vector<pid_t>& before,
                                      std::chrono::milliseconds patience) {
  EventThreadReport r;
  const auto give_up = std::chrono::steady_clock::now() + patience;
  std::vector<pid_t> found;
  for (;;) {
    for (const pid_t tid : process_threads())
      if (!std::binary_search(before.begin(), before.end(), tid) &&
          std::find(found.begin(), found.end(), tid) == found.end() &&
          in_timed_private_futex_wait(tid))
        found.push_back(tid);
    if (!found.empty() || std::chrono::steady_clock::now() >= give_up) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (found.empty()) {
    r.note = "no thread started by the participant's creation waits like Fast DDS's event thread";
    return r;
  }
  auto refuse = [&r](pid_t tid, const std::string& why) {
    r.note += (r.note.empty() ? "" : "; ") + std::to_string(tid) + ": " + why;
  };
  for (const pid_t tid : found) {
    const int policy = sched_getscheduler(tid);
    if (policy == SCHED_OTHER || policy == SCHED_BATCH) {
      if (setpriority(PRIO_PROCESS, static_cast<id_t>(tid), kLoweredEventThreadNice) != 0) {
        refuse(tid, std::strerror(errno));
        continue;
      }
    } else {
      // A real-time thread is kept: lowered to SCHED_FIFO 1 beside SCHED_FIFO 50 loop threads,
      // Fast DDS's flow-controller thread spun at 100 % waiting for it (event_thread.hpp).
      refuse(tid, policy < 0                                   ? std::strerror(errno)
                  : policy == SCHED_FIFO || policy == SCHED_RR ? "real-time policy kept"
                                                               : "its scheduling policy is kept");
      continue;
    }
    r.tids.push_back(tid);
  }
  return r;
}

}  // namespace jointnet::dds
