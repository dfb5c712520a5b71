#pragma once
// Shared by the integration tests whose nodes can die without cleaning up (SIGKILL, SIGHUP, a
// killed launcher): the files they leave in /dev/shm for the test's own DDS domains.
#include <chrono>
#include <initializer_list>
#include <vector>

#include "cli_test_support.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/launcher/domain.hpp"

namespace jointnet::cli_test {

/// Declared first in a test (so that it ends after every process object of the test): at the end
/// it waits (≤ 10 s) for the jointnet nodes on its domains to be gone, then removes what dead
/// processes left in /dev/shm: the data segments of killed processes (dds::clean_shm), the SHM
/// port files of its domains only (dds::remove_dead_domain_shm: a killed sender leaves the
/// segments of the ports it wrote to, which no lock file names) and their claim files of a killed
/// `jointnet run` (deploy::remove_stale_domain_claim). Only the test's own domains: no other run
/// uses them, so removing their ports cannot race with another run's participant.
class DomainCleanup {
 public:
  DomainCleanup(std::initializer_list<int> domains) : domains_(domains) {}
  ~DomainCleanup() {
    for (const int d : domains_)
      wait_until([d] { return count_nodes(d) == 0; }, std::chrono::seconds(10),
                 std::chrono::milliseconds(50));
    dds::clean_shm();
    for (const int d : domains_) {
      dds::remove_dead_domain_shm(d);
      deploy::remove_stale_domain_claim(d);
    }
  }
  DomainCleanup(const DomainCleanup&) = delete;
  DomainCleanup& operator=(const DomainCleanup&) = delete;

 private:
  std::vector<int> domains_;
};

}  // namespace jointnet::cli_test
