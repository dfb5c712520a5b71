#pragma once
/// Test and launcher helper: clean the shared-memory files Fast DDS leaves in /dev/shm when a
/// process is killed.

#include <string>

namespace jointnet::dds {

/// Runs `fastdds shm clean`, which removes the /dev/shm/fastrtps_* segments and port files that no
/// live process holds (a live participant's files are kept, so it is safe while other tests run).
/// Returns true if the tool ran and exited 0. Never throws.
bool clean_shm() noexcept;

/// Number of /dev/shm entries whose name starts with "fastrtps_" (for tests that check cleanup).
int count_shm_files() noexcept;

}  // namespace jointnet::dds
