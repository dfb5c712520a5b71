// Unit tests of the DDS helpers (jointnet::dds) and of deploy/qos/jointnet_qos.xml as Fast DDS 2.9
// parses it. Each test that creates participants uses its own domain id.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/error.hpp"

namespace jointnet::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

const std::string kTreeQos = std::string(JOINTNET_SOURCE_DIR) + "/deploy/qos/jointnet_qos.xml";

class DdsTest : public ::testing::Test {
 protected:
  void TearDown() override { clean_shm(); }
};

// XML forbids "--" inside a comment. Fast DDS's parser accepts it, but a strict one (xmllint,
// Python's, a user's editor) refuses the whole file: a comment that names a command-line flag
// must not spell it with its dashes.
TEST(QosFile, NoCommentHoldsADoubleHyphen) {
  std::ifstream in(kTreeQos);
  ASSERT_TRUE(in) << kTreeQos;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find("<!--"), std::string::npos);  // the file has comments to check
  for (std::size_t open = text.find("<!--"); open != std::string::npos;
       open = text.find("<!--", open + 4)) {
    const std::size_t body = open + 4, close = text.find("-->", body);
    ASSERT_NE(close, std::string::npos) << "a comment that never ends, at byte " << open;
    const std::size_t dashes = text.find("--", body);
    EXPECT_GE(dashes, close) << kTreeQos << ":"
                             << std::count(text.begin(), text.begin() + static_cast<long>(dashes),
                                           '\n') +
                                    1
                             << ": \"--\" inside a comment";
    open = close;
  }
}

TEST(FindQosFile, ExplicitThenEnvThenShareDir) {
  unsetenv("JOINTNET_QOS_FILE");
  // The default is share/jointnet/qos of the build tree, a link to the source's deploy/qos.
  EXPECT_TRUE(std::filesystem::equivalent(find_qos_file(), kTreeQos)) << find_qos_file();
  EXPECT_EQ(find_qos_file(kTreeQos), std::filesystem::path(kTreeQos));
  try {
    find_qos_file("/nonexistent/q.xml");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/q.xml (from --qos-file)"),
              std::string::npos);
  }
  setenv("JOINTNET_QOS_FILE", "/nonexistent/env.xml", 1);
  EXPECT_THROW(find_qos_file(), std::runtime_error);
  EXPECT_EQ(find_qos_file(kTreeQos), std::filesystem::path(kTreeQos));  // explicit wins
  setenv("JOINTNET_QOS_FILE", kTreeQos.c_str(), 1);
  // The default is share/jointnet/qos of the build tree, a link to the source's deploy/qos.
  EXPECT_TRUE(std::filesystem::equivalent(find_qos_file(), kTreeQos)) << find_qos_file();
  unsetenv("JOINTNET_QOS_FILE");
}

TEST(ResolveDomain, CliThenEnvThenZeroWithRangeCheck) {
  unsetenv("JOINTNET_DOMAIN");
  EXPECT_EQ(resolve_domain(std::nullopt), 0);
  EXPECT_EQ(resolve_domain(17), 17);
  setenv("JOINTNET_DOMAIN", "42", 1);
  EXPECT_EQ(resolve_domain(std::nullopt), 42);
  EXPECT_EQ(resolve_domain(3), 3);
  setenv("JOINTNET_DOMAIN", "4x", 1);
  EXPECT_THROW(resolve_domain(std::nullopt), jointnet::ConfigError);
  setenv("JOINTNET_DOMAIN", "500", 1);
  try {
    resolve_domain(std::nullopt);
    FAIL() << "no throw";
  } catch (const jointnet::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("$JOINTNET_DOMAIN = 500"), std::string::npos);
  }
  EXPECT_THROW(resolve_domain(-1), jointnet::ConfigError);
  unsetenv("JOINTNET_DOMAIN");
  // 231 is the last domain whose 64 initial-peer ports fit in 16 bits: on 232 Fast DDS 2.9 would
  // exit(EXIT_FAILURE) while creating the participant, with no jointnet message.
  EXPECT_EQ(resolve_domain(231), 231);
  try {
    resolve_domain(232);
    FAIL() << "no throw";
  } catch (const jointnet::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--domain = 232 is out of range (expected a DDS domain "
                                         "id 0..231): on 232 the 64 initial peers"),
              std::string::npos)
        << e.what();
  }
}

// --- the XML, as Fast DDS parses it -----------------------------------------------------------
fdds::DomainParticipantQos participant_profile(const std::string& name) {
  auto* f = fdds::DomainParticipantFactory::get_instance();
  EXPECT_EQ(f->load_XML_profiles_file(kTreeQos), ReturnCode_t::RETCODE_OK);
  fdds::DomainParticipantQos qos;
  EXPECT_EQ(f->get_participant_qos_from_profile(name, qos), ReturnCode_t::RETCODE_OK) << name;
  return qos;
}

void expect_loopback_udp(const fdds::DomainParticipantQos& qos, const std::string& profile) {
  int udp = 0;
  for (const auto& t : qos.transport().user_transports) {
    if (auto* u = dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
      ++udp;
      EXPECT_EQ(u->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"}) << profile;
      EXPECT_GE(u->maxInitialPeersRange, 32u) << profile;
    }
  }
  EXPECT_EQ(udp, 1) << profile;
  const auto& b = qos.wire_protocol().builtin;
  if (profile == "jointnet_swap_client") {
    // The one-shot swap client announces to no one: it hears the designer node's announcements
    // (the designer's initial peers cover its port) and answers them (issue 14, target 4).
    EXPECT_TRUE(b.initialPeersList.empty()) << profile;
  } else {
    ASSERT_EQ(b.initialPeersList.size(), 1u) << profile;
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(*b.initialPeersList.begin()),
              "127.0.0.1");
  }
  ASSERT_EQ(b.metatrafficUnicastLocatorList.size(), 1u) << profile;
  EXPECT_EQ(
      eprosima::fastrtps::rtps::IPLocator::toIPv4string(*b.metatrafficUnicastLocatorList.begin()),
      "127.0.0.1");
}

int count_shm(const fdds::DomainParticipantQos& qos) {
  int n = 0;
  for (const auto& t : qos.transport().user_transports)
    if (dynamic_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get())) ++n;
  return n;
}

// Localhost only, and no shared memory (session 8: a peer killed inside a shared-memory send
// stalls or aborts the others; jointnet_qos.xml, tests/integration/shm_kill_test.cpp).
TEST(QosProfiles, DefaultParticipantIsLocalhostOnly) {
  const auto qos = participant_profile(kDefaultParticipantProfile);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_EQ(count_shm(qos), 0);
  expect_loopback_udp(qos, kDefaultParticipantProfile);
  EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
}

TEST(QosProfiles, UdpOnlyAndShmOnly) {
  const auto udp = participant_profile("udp_only");
  EXPECT_FALSE(udp.transport().use_builtin_transports);
  EXPECT_EQ(udp.transport().user_transports.size(), 1u);
  expect_loopback_udp(udp, "udp_only");
  const auto shm = participant_profile("shm_only");
  EXPECT_FALSE(shm.transport().use_builtin_transports);
  EXPECT_EQ(shm.transport().user_transports.size(), 1u);
  EXPECT_EQ(count_shm(shm), 1);
  // The opt-in shared-memory profile: the default before session 8.
  const auto shm_udp = participant_profile("shm_udp");
  EXPECT_FALSE(shm_udp.transport().use_builtin_transports);
  EXPECT_EQ(shm_udp.transport().user_transports.size(), 2u);
  EXPECT_EQ(count_shm(shm_udp), 1);
  expect_loopback_udp(shm_udp, "shm_udp");
  // The default's siblings have no shared memory either.
  for (const char* name : {"jointnet_coordinator", "jointnet_swap_client"})
    EXPECT_EQ(count_shm(participant_profile(name)), 0) << name;
}

// The participant as created (not only the profile as parsed) is localhost-only: the QoS the
// running DomainParticipant reports carries the profile's transports and peers.
TEST_F(DdsTest, CreatedParticipantUsesTheLocalhostOnlyProfile) {
  Participant p({"jointnet-test-created", 159, "", kDefaultParticipantProfile});
  const fdds::DomainParticipantQos& qos = p.native().get_qos();
  EXPECT_EQ(qos.name().to_string(), "jointnet-test-created");
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_EQ(count_shm(qos), 0);
  expect_loopback_udp(qos, "created participant");
  EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
}

// Every participant profile the QoS file defines (read from the file itself, so a profile added
// later is covered too), created through Participant as every node creates it: no builtin
// transports, no multicast, UDP only on 127.0.0.1. The deployment_* profiles, used only inside a
// deployment's own namespaces, bind to the deployment's addresses instead
// (tests/deploy/placement_test.cpp checks them).
TEST_F(DdsTest, EveryParticipantProfileInTheFileCreatesALocalhostOnlyParticipant) {
  std::ifstream in(kTreeQos);
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  const std::regex re(R"re(<participant\s+profile_name="([^"]+)")re");
  std::vector<std::string> names;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), re); it != std::sregex_iterator();
       ++it)
    names.push_back((*it)[1]);
  ASSERT_GE(names.size(), 4u) << "jointnet_default, jointnet_coordinator, udp_only, shm_only";
  EXPECT_NE(std::find(names.begin(), names.end(), "jointnet_coordinator"), names.end());
  for (const auto& name : names) {
    if (name.rfind("deployment_", 0) == 0 || name.rfind("containers_", 0) == 0) continue;
    SCOPED_TRACE(name);
    Participant p({"jointnet-test-profile", 196, "", name});
    const fdds::DomainParticipantQos& qos = p.native().get_qos();
    EXPECT_FALSE(qos.transport().use_builtin_transports);
    EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
    EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
    int udp = 0;
    for (const auto& t : qos.transport().user_transports) {
      if (dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) ++udp;
    }
    if (udp > 0)
      expect_loopback_udp(qos, name);  // shm_only has no socket at all
    else
      EXPECT_EQ(count_shm(qos), 1);
  }
}

TEST_F(DdsTest, ReaderWriterProfilesHaveTheDocumentedQos) {
  Participant p({"jointnet-test-qos", 160, "", kDefaultParticipantProfile});
  struct Expect {
    const char* name;
    fdds::ReliabilityQosPolicyKind reliability;
    fdds::DurabilityQosPolicyKind durability;
    int depth;
  };
  const Expect writers[] = {
      {"state_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 4},
      {"command_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 4},
      {"gains_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1},
      {"reference_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1},
      {"commit_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1},
      {"status_writer", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1}};
  for (const auto& e : writers) {
    fdds::DataWriterQos w;
    ASSERT_EQ(p.publisher()->get_datawriter_qos_from_profile(e.name, w), ReturnCode_t::RETCODE_OK)
        << e.name;
    EXPECT_EQ(w.reliability().kind, e.reliability) << e.name;
    EXPECT_EQ(w.durability().kind, e.durability) << e.name;
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS) << e.name;
    EXPECT_EQ(w.history().depth, e.depth) << e.name;
    EXPECT_EQ(w.data_sharing().kind(), fdds::OFF) << e.name;
    std::string reader = e.name;
    reader.replace(reader.find("_writer"), 7, "_reader");
    fdds::DataReaderQos r;
    ASSERT_EQ(p.subscriber()->get_datareader_qos_from_profile(reader, r), ReturnCode_t::RETCODE_OK)
        << reader;
    EXPECT_EQ(r.reliability().kind, e.reliability) << reader;
    EXPECT_EQ(r.durability().kind, e.durability) << reader;
    EXPECT_EQ(r.history().depth, e.depth) << reader;
  }
}

TEST(Participant, UnknownProfileOrBadFileThrowsWithTheName) {
  try {
    Participant p({"x", 161, "", "no_such_profile"});
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos) << e.what();
  }
  const std::string bad = ::testing::TempDir() + "/jointnet_bad_qos.xml";
  std::ofstream(bad) << "<dds><profiles><participant profile_name=\"p\"><rtps><bogus/></rtps>"
                        "</participant></profiles></dds>";
  try {
    Participant p({"x", 161, bad, "p"});
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

// --- conversions ------------------------------------------------------------------------------
TEST(Convert, RoundTripsEveryType) {
  StateSample s{3, 12345, 12.345, 0.1, -0.2, 0.3, -0.4, 987654321};
  msg::JointState ms;
  to_msg(s, ms);
  const StateSample s2 = from_msg(ms);
  EXPECT_EQ(s2.joint_id, 3);
  EXPECT_EQ(s2.tick, 12345u);
  EXPECT_EQ(s2.thetad, -0.4);
  EXPECT_EQ(s2.publish_ns, 987654321);

  CommandSample c{2, 7, 1.5, 0.17, -0.01, 9, kCommandSaturated, 11, 22, 33};
  msg::JointCommand mc;
  to_msg(c, mc);
  const CommandSample c2 = from_msg(mc);
  EXPECT_EQ(c2.u, 1.5);
  EXPECT_EQ(c2.integrator, -0.01);
  EXPECT_EQ(c2.gains_version, 9u);
  EXPECT_EQ(c2.flags, kCommandSaturated);
  EXPECT_EQ(c2.receive_ns, 22);

  GainsSample g;
  g.joint_id = 4;
  g.version = 2;
  g.k = {-73.76, 0.51, 147.38, 0.8, -0.49};
  g.feedforward = 0.25;
  g.voltage_limit_v = 24;
  g.activation_tick = 99;
  g.mode = GainsMode::kStage;
  g.integrate_link_position = true;
  g.bumpless = false;
  msg::JointGains mg;
  to_msg(g, mg);
  const GainsSample g2 = from_msg(mg);
  EXPECT_EQ(g2.k, g.k);
  EXPECT_EQ(g2.mode, GainsMode::kStage);
  EXPECT_TRUE(g2.integrate_link_position);
  EXPECT_FALSE(g2.bumpless);
  EXPECT_EQ(g2.activation_tick, 99u);

  ReferenceSample r{2, 5, ReferenceKind::kCosine, -0.1745, 1.0, 0.1745, 0.001, 1000};
  msg::JointReference mr;
  to_msg(r, mr);
  const ReferenceSample r2 = from_msg(mr);
  EXPECT_EQ(r2.kind, ReferenceKind::kCosine);
  EXPECT_EQ(r2.amplitude_rad, -0.1745);
  EXPECT_EQ(r2.start_tick, 1000u);

  StatusSample st;
  st.joint_id = 1;
  st.health = AgentHealth::kFault;
  st.message = std::string(300, 'x');
  st.gains_rejected = 3;
  msg::AgentStatus mst;
  to_msg(st, mst);
  const StatusSample st2 = from_msg(mst);
  EXPECT_EQ(st2.health, AgentHealth::kFault);
  EXPECT_EQ(st2.message.size(), 256u);  // bounded on the wire
  EXPECT_EQ(st2.gains_rejected, 3u);

  GainsCommitSample gc{7, 1234, true};
  msg::GainsCommit mgc;
  to_msg(gc, mgc);
  EXPECT_EQ(from_msg(mgc).activation_tick, 1234u);
  EXPECT_TRUE(from_msg(mgc).abort);
}

// --- real pub/sub (two participants in this process) ---------------------------------------
TEST(JointTopics, NamesArePerJointAndPerKind) {
  EXPECT_EQ(joint_topic_name<StateTopic>(1), "jointnet/j1/state");
  EXPECT_EQ(joint_topic_name<CommandTopic>(12), "jointnet/j12/command");
  EXPECT_EQ(joint_topic_name<GainsTopic>(3), "jointnet/j3/gains");
  EXPECT_EQ(joint_topic_name<ReferenceTopic>(4), "jointnet/j4/reference");
  EXPECT_EQ(joint_topic_name<StatusTopic>(2), "jointnet/j2/status");
  EXPECT_NE(joint_topic_name<StateTopic>(1), joint_topic_name<StateTopic>(11));
}

TEST_F(DdsTest, JointTopicDeliversOnlyThatJoint) {
  Participant pub({"jointnet-test-pub", 162, "", kDefaultParticipantProfile});
  Participant sub({"jointnet-test-sub", 162, "", kDefaultParticipantProfile});
  JointWriters<StateTopic> w(pub, 3);
  Reader<StateTopic> r(sub, JointTopic{2});
  EXPECT_EQ(r.topic_name(), "jointnet/j2/state");
  EXPECT_EQ(w.at(2).topic_name(), "jointnet/j2/state");
  ASSERT_TRUE(w.at(2).wait_for_matched(1, 10s));
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  EXPECT_EQ(w.joints_matched(), 1);  // only joint 2's topic has a reader
  EXPECT_EQ(w.at(1).matched(), 0);
  EXPECT_EQ(w.at(3).matched(), 0);
  for (std::uint16_t j = 1; j <= 3; ++j) {
    StateSample s;
    s.joint_id = j;
    s.tick = 10u + j;
    s.publish_ns = monotonic_ns();
    ASSERT_TRUE(w.write(s));
  }
  StateSample bad;
  bad.joint_id = 4;  // no such joint: not written anywhere
  EXPECT_FALSE(w.write(bad));
  Received<StateSample> got;
  ASSERT_TRUE(r.take_wait(got, 5s));
  EXPECT_EQ(got.value.joint_id, 2);
  EXPECT_EQ(got.value.tick, 12u);
  EXPECT_GE(got.receive_ns, got.value.publish_ns);
  // Nothing else arrives: publish a marker for joint 2 and check it is the next sample.
  StateSample marker;
  marker.joint_id = 2;
  marker.tick = 99;
  ASSERT_TRUE(w.write(marker));
  ASSERT_TRUE(r.take_wait(got, 5s));
  EXPECT_EQ(got.value.tick, 99u);
  EXPECT_FALSE(r.take(got));
}

TEST_F(DdsTest, JointReadersTakeEveryJointAndNameTheTopic) {
  Participant pub({"jointnet-test-agents", 166, "", kDefaultParticipantProfile});
  Participant sub({"jointnet-test-plant", 166, "", kDefaultParticipantProfile});
  Notifier wake;
  JointReaders<CommandTopic> r(sub, 3, &wake);
  Writer<CommandTopic> w1(pub, JointTopic{1});
  Writer<CommandTopic> w3(pub, JointTopic{3});
  ASSERT_TRUE(w1.wait_for_matched(1, 10s));
  ASSERT_TRUE(w3.wait_for_matched(1, 10s));
  ASSERT_TRUE(r.at(1).wait_for_matched(1, 10s));
  ASSERT_TRUE(r.at(3).wait_for_matched(1, 10s));
  EXPECT_EQ(r.joints_matched(), 2);
  EXPECT_EQ(r.matched(), 2);
  CommandSample c;
  c.joint_id = 1;
  c.u = 1.5;
  ASSERT_TRUE(w1.write(c));
  c.joint_id = 2;  // a wrong joint id on joint 3's topic: the reader reports the topic's joint
  c.u = -2.0;
  ASSERT_TRUE(w3.write(c));
  std::map<std::uint16_t, CommandSample> by_topic;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  Received<CommandSample> got;
  std::uint16_t topic_joint = 0;
  while (by_topic.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    const auto seen = wake.generation();
    while (r.take(got, &topic_joint)) by_topic[topic_joint] = got.value;
    if (by_topic.size() < 2) wake.wait_until(seen, deadline);
  }
  ASSERT_EQ(by_topic.size(), 2u);
  EXPECT_EQ(by_topic.at(1).joint_id, 1);
  EXPECT_EQ(by_topic.at(1).u, 1.5);
  EXPECT_EQ(by_topic.at(3).joint_id, 2);
  EXPECT_EQ(by_topic.at(3).u, -2.0);
  EXPECT_FALSE(r.take(got));
  EXPECT_THROW(JointReaders<CommandTopic>(sub, 0), jointnet::ConfigError);
}

// A sample with another joint id on a joint's topic is a DDS instance of its own; Fast DDS then
// reports that instance's 5 ms deadline as missed every period for as long as the reader lives
// (the fuzz test's hostile peer made every agent and the plant see ~200 misses a second, each a
// wake-up and a status). Only the own joint's instance counts (domain 38).
TEST_F(DdsTest, AForgedJointIdOnAJointsTopicIsDeliveredButCountsNoDeadlineMiss) {
  Participant pub({"jointnet-test-agent", 38, "", kDefaultParticipantProfile});
  Participant sub({"jointnet-test-plant", 38, "", kDefaultParticipantProfile});
  Notifier wake;
  Reader<CommandTopic> r(sub, JointTopic{1}, &wake);
  Writer<CommandTopic> w(pub, JointTopic{1});
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  CommandSample c;
  c.joint_id = 1;
  Received<CommandSample> got;
  std::uint64_t forged_taken = 0;
  // 400 ms of the joint's commands every 1 ms, one forged joint id 9 after 50 ms. Real misses
  // come from gaps of the writing loop itself (a loaded machine): bounded by them.
  std::int64_t real_bound = 0, last = monotonic_ns();
  for (int k = 0; k < 400; ++k) {
    c.tick = static_cast<std::uint64_t>(k);
    c.joint_id = k == 50 ? 9 : 1;
    ASSERT_TRUE(w.write(c));
    const std::int64_t now = monotonic_ns();
    real_bound += (now - last) / 5'000'000;
    last = now;
    while (r.take(got)) forged_taken += got.value.joint_id == 9 ? 1 : 0;
    std::this_thread::sleep_for(1ms);
  }
  while (r.take(got)) forged_taken += got.value.joint_id == 9 ? 1 : 0;
  const std::uint64_t misses = r.health().deadline_misses;
  std::printf(
      "[ forged instance ] deadline misses %llu while the joint wrote every 1 ms (gaps "
      "allow %lld); the forged instance was silent 350 ms (70 periods)\n",
      static_cast<unsigned long long>(misses), static_cast<long long>(real_bound));
  EXPECT_EQ(forged_taken, 1u);  // delivered: the node refuses and counts it
  // (+10: delivery itself may stall on a loaded machine; the forged instance alone made >= 70.)
  EXPECT_LE(misses, static_cast<std::uint64_t>(real_bound) + 10);
  // Positive control: the joint's own writer now silent: its misses are counted (one per 5 ms).
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + 5s;
  while (r.health().deadline_misses < misses + 5 && std::chrono::steady_clock::now() < deadline)
    wake.wait_until(wake.generation(), std::chrono::steady_clock::now() + 10ms);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ own instance ] %llu deadline misses after %.0f ms of silence\n",
              static_cast<unsigned long long>(r.health().deadline_misses - misses), ms);
  EXPECT_GE(r.health().deadline_misses, misses + 5);
  EXPECT_GT(r.health().last_deadline_miss_ns, 0);
}

// The classifier that finds Fast DDS's event thread (event_thread.hpp): a thread in a timed
// std::condition_variable wait is one; a thread waiting without a timeout, or in a read, is not.
TEST(EventThread, OnlyATimedPrivateFutexWaitLooksLikeTheEventThread) {
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  std::atomic<pid_t> timed{0}, untimed{0}, reading{0};
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::thread a([&] {
    timed = ::gettid();
    std::unique_lock lock(m);
    while (!stop) cv.wait_for(lock, 10s);
  });
  std::thread b([&] {
    untimed = ::gettid();
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return stop; });
  });
  std::thread c([&] {
    reading = ::gettid();
    char x;
    (void)!::read(fds[0], &x, 1);
  });
  // Until each has reached its wait (at most 5 s on a loaded machine).
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  auto in_syscall = [](pid_t tid, long nr) {
    std::ifstream f("/proc/self/task/" + std::to_string(tid) + "/syscall");
    long got = -2;
    return tid != 0 && (f >> got) && got == nr;
  };
  while (!(in_syscall(timed, SYS_futex) && in_syscall(untimed, SYS_futex) &&
           in_syscall(reading, SYS_read)) &&
         std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(1ms);
  EXPECT_TRUE(in_timed_private_futex_wait(timed));
  EXPECT_FALSE(in_timed_private_futex_wait(untimed));
  EXPECT_FALSE(in_timed_private_futex_wait(reading));
  EXPECT_FALSE(in_timed_private_futex_wait(::gettid()));  // running
  EXPECT_FALSE(in_timed_private_futex_wait(0));           // no such thread
  const std::vector<pid_t> all = process_threads();
  for (const pid_t t : {pid_t(timed), pid_t(untimed), pid_t(reading), ::gettid()})
    EXPECT_TRUE(std::binary_search(all.begin(), all.end(), t)) << t;
  {
    std::lock_guard lock(m);
    stop = true;
  }
  cv.notify_all();
  ASSERT_EQ(::write(fds[1], "x", 1), 1);
  a.join();
  b.join();
  c.join();
  ::close(fds[0]);
  ::close(fds[1]);
}

// Fast DDS runs every Reader's deadline timer on the participant's event thread: the thread the
// Participant lowered to nice 19 must be the one that calls on_requested_deadline_missed, and the
// only thread the participant's creation put at nice 19 (an earlier test's shared-memory
// participant may have left Fast DDS's per-process SHM watchdog thread there). By default
// (lower_event_thread false) nothing is changed (domain 68).
TEST_F(DdsTest, TheThreadLoweredIsTheEventThreadThatFiresTheDeadlines) {
  struct Spy final : fdds::DataReaderListener {
    void on_requested_deadline_missed(fdds::DataReader*,
                                      const fdds::RequestedDeadlineMissedStatus&) override {
      tid.store(::gettid());
    }
    std::atomic<pid_t> tid{0};
  } spy;
  auto lowered = [] {  // the threads of this process not at nice 0
    std::set<pid_t> v;
    for (const pid_t t : process_threads())
      if (::getpriority(PRIO_PROCESS, t) != 0) v.insert(t);
    return v;
  };
  const std::set<pid_t> before = lowered();
  {
    // The default: nothing changed.
    Participant untouched({"jointnet-test-event-thread", 68, "", kDefaultParticipantProfile});
    EXPECT_TRUE(untouched.event_thread().tids.empty()) << untouched.event_thread().describe();
    EXPECT_EQ(lowered(), before);
  }
  ParticipantOptions o{"jointnet-test-event-thread", 68, "", kDefaultParticipantProfile};
  o.lower_event_thread = true;
  Participant p(o);
  const EventThreadReport& e = p.event_thread();
  std::printf("[ event thread ] %s\n", e.describe().c_str());
  ASSERT_EQ(e.tids.size(), 1u) << e.describe();
  EXPECT_NE(e.describe().find(": nice 19"), std::string::npos) << e.describe();
  EXPECT_EQ(::getpriority(PRIO_PROCESS, e.tids[0]), kLoweredEventThreadNice);
  std::set<pid_t> expected = before;
  expected.insert(e.tids[0]);
  EXPECT_EQ(lowered(), expected);
  Reader<CommandTopic> r(p, JointTopic{1});
  Writer<CommandTopic> w(p, JointTopic{1});
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_EQ(r.native().set_listener(&spy, fdds::StatusMask::requested_deadline_missed()),
            ReturnCode_t::RETCODE_OK);
  CommandSample c;
  c.joint_id = 1;
  ASSERT_TRUE(w.write(c));  // then silent: the 5 ms deadline is missed
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (spy.tid.load() == 0 && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(1ms);
  r.native().set_listener(nullptr);
  EXPECT_EQ(spy.tid.load(), e.tids[0]);
}

// Under a real-time policy (a node's --rt-priority) the event thread keeps the policy it
// inherited (event_thread.hpp says why not SCHED_FIFO 1; domain 69; needs root or CAP_SYS_NICE).
TEST_F(DdsTest, AnEventThreadUnderSchedFifoKeepsItsPolicy) {
  std::string report, error;
  int policy = -1, priority = -1;
  bool refused = false;
  std::thread t([&] {
    sched_param sp{};
    sp.sched_priority = 20;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      refused = true;
      return;
    }
    const std::vector<pid_t> before = process_threads();
    try {
      ParticipantOptions o{"jointnet-test-event-thread-rt", 69, "", kDefaultParticipantProfile};
      o.lower_event_thread = true;
      Participant p(o);
      report = p.event_thread().describe();
      if (!p.event_thread().tids.empty()) error = "a thread was lowered";
      for (const pid_t tid : process_threads())  // every thread the participant started
        if (!std::binary_search(before.begin(), before.end(), tid) &&
            in_timed_private_futex_wait(tid)) {
          sched_param got{};
          policy = sched_getscheduler(tid);
          if (sched_getparam(tid, &got) == 0) priority = got.sched_priority;
        }
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  t.join();
  if (refused) GTEST_SKIP() << "SCHED_FIFO not permitted here";
  std::printf("[ under SCHED_FIFO 20 ] %s\n", report.c_str());
  EXPECT_EQ(error, "");
  EXPECT_NE(report.find("left alone"), std::string::npos) << report;
  EXPECT_NE(report.find("real-time policy kept"), std::string::npos) << report;
  EXPECT_EQ(policy, SCHED_FIFO);
  EXPECT_EQ(priority, 20);
}

// A ReaderHook sees each sample in the thread that delivers it and decides its fate: consumed
// (never queued, nobody woken) or queued and woken. The agent computes its command in the hook
// (issue 14, domain 67). A wake-up is counted as a change of the notifier's generation; the 5 ms
// deadline of the command topic wakes it too, so those are subtracted. (Both participants are in
// this process, so Fast DDS delivers intra-process, in the writing thread; between processes it is
// the receiving participant's transport thread.)
TEST_F(DdsTest, AReaderHookConsumesQueuesQuietlyOrWakesInTheDeliveringThread) {
  struct Hook final : ReaderHook<CommandSample> {
    Delivery on_sample(Received<CommandSample>& s) noexcept override {
      std::lock_guard lock(mutex);
      ticks.push_back(s.value.tick);
      stamped = stamped && s.receive_ns > 0;
      return s.value.tick % 3 == 0 ? Delivery::kConsumed : Delivery::kQueueAndWake;
    }
    std::size_t seen() {
      std::lock_guard lock(mutex);
      return ticks.size();
    }
    std::mutex mutex;
    std::vector<std::uint64_t> ticks;
    bool stamped = true;
  };
  Participant pub({"jointnet-test-agent", 67, "", kDefaultParticipantProfile});
  Participant sub({"jointnet-test-plant", 67, "", kDefaultParticipantProfile});
  Notifier wake;
  Reader<CommandTopic> r(sub, JointTopic{1}, &wake);
  Hook hook;
  r.set_hook(&hook);
  Writer<CommandTopic> w(pub, JointTopic{1});
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  CommandSample c;
  c.joint_id = 1;
  Received<CommandSample> got;
  std::vector<std::uint64_t> queued;
  std::uint64_t wakes = 0;
  for (std::uint64_t k = 0; k < 30; ++k) {
    const std::uint64_t gen = wake.generation();
    const std::uint64_t misses = r.health().deadline_misses;
    c.tick = k;
    ASSERT_TRUE(w.write(c));
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (hook.seen() < k + 1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(100us);
    ASSERT_EQ(hook.seen(), k + 1) << "the hook never saw tick " << k;
    std::this_thread::sleep_for(1ms);  // a wake-up, if any, has happened by now
    wakes += (wake.generation() - gen) - (r.health().deadline_misses - misses);
    while (r.take(got)) queued.push_back(got.value.tick);
  }
  r.set_hook(nullptr);
  EXPECT_TRUE(hook.stamped);
  std::vector<std::uint64_t> expected_queue;
  for (std::uint64_t k = 0; k < 30; ++k)
    if (k % 3 != 0) expected_queue.push_back(k);
  EXPECT_EQ(queued, expected_queue);  // consumed ones never queued
  EXPECT_EQ(wakes, 20u);              // exactly the queued ones woke
  // Without the hook every sample is queued and wakes again (the positive control).
  const std::uint64_t gen = wake.generation();
  c.tick = 30;
  ASSERT_TRUE(w.write(c));
  ASSERT_TRUE(r.take_wait(got, 5s));
  EXPECT_EQ(got.value.tick, 30u);
  EXPECT_GT(wake.generation(), gen);
}

/// Sends `forged` samples with joint ids 2..forged+1 on joint 1's topic of Traits from a peer that
/// stays alive, then the real joint 1's samples from another: true if the fresh reader got a real
/// one within 3 s. Domain 64.
template <class Traits>
bool real_joint_heard_after_a_forged_flood(int forged, int* forged_taken) {
  Participant hostile({"jointnet-test-forger", 64, "", kDefaultParticipantProfile});
  Participant real({"jointnet-test-real", 64, "", kDefaultParticipantProfile});
  Participant sub({"jointnet-test-reader", 64, "", kDefaultParticipantProfile});
  Reader<Traits> r(sub, JointTopic{1}, nullptr, Traits::kReaderProfile, 256);
  Writer<Traits> f(hostile, JointTopic{1});
  EXPECT_TRUE(f.wait_for_matched(1, 10s));
  EXPECT_TRUE(r.wait_for_matched(1, 10s));
  typename Traits::Value v{};
  Received<typename Traits::Value> got;
  *forged_taken = 0;
  for (int id = 2; id < 2 + forged; ++id) {
    v.joint_id = static_cast<std::uint16_t>(id);
    (void)f.write(v);  // a refusal is the forger's problem
  }
  // Every forged sample has reached the reader (or 2 s): the real one comes after them all.
  const auto until = std::chrono::steady_clock::now() + 2s;
  while (*forged_taken < forged && std::chrono::steady_clock::now() < until)
    if (r.take_wait(got, 50ms)) ++*forged_taken;
  Writer<Traits> w(real, JointTopic{1});
  EXPECT_TRUE(w.wait_for_matched(1, 10s));
  EXPECT_TRUE(r.wait_for_matched(2, 10s));
  v.joint_id = 1;
  const auto deadline = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < deadline) {
    EXPECT_TRUE(w.write(v));
    while (r.take(got))
      if (got.value.joint_id == 1) return true;
    std::this_thread::sleep_for(1ms);
  }
  return false;
}

// Fast DDS's default resource limits give a keyed reader 10 instances: forged joint ids on a
// joint's topic, sent to a fresh reader before the real joint's first sample, must not fill them
// and deny the real joint (issue 12). 20 forged ids from a peer that stays alive, on the topics an
// agent and the plant read (domain 64).
TEST_F(DdsTest, AFloodOfForgedJointIdsNeverLocksTheRealJointOut) {
  constexpr int kForged = 20;
  int taken = 0;
  EXPECT_TRUE(real_joint_heard_after_a_forged_flood<CommandTopic>(kForged, &taken)) << "command";
  std::printf("[ forged flood ] command: %d of %d forged samples delivered\n", taken, kForged);
  EXPECT_TRUE(real_joint_heard_after_a_forged_flood<StateTopic>(kForged, &taken)) << "state";
  std::printf("[ forged flood ] state: %d of %d forged samples delivered\n", taken, kForged);
  EXPECT_TRUE(real_joint_heard_after_a_forged_flood<GainsTopic>(kForged, &taken)) << "gains";
  std::printf("[ forged flood ] gains: %d of %d forged samples delivered\n", taken, kForged);
  EXPECT_TRUE(real_joint_heard_after_a_forged_flood<ReferenceTopic>(kForged, &taken))
      << "reference";
  std::printf("[ forged flood ] reference: %d of %d forged samples delivered\n", taken, kForged);
  EXPECT_TRUE(real_joint_heard_after_a_forged_flood<StatusTopic>(kForged, &taken)) << "status";
  std::printf("[ forged flood ] status: %d of %d forged samples delivered\n", taken, kForged);
}

TEST_F(DdsTest, GainsAreTransientLocalForLateReaders) {
  Participant pub({"jointnet-test-designer", 163, "", kDefaultParticipantProfile});
  JointWriters<GainsTopic> w(pub, 2);
  GainsSample g;
  g.joint_id = 1;
  g.version = 7;
  g.k = {1, 2, 3, 4, 5};
  ASSERT_TRUE(w.write(g));
  g.joint_id = 2;
  g.version = 8;
  ASSERT_TRUE(w.write(g));
  // The reader is created after the samples were written.
  Participant sub({"jointnet-test-late-agent", 163, "", kDefaultParticipantProfile});
  Reader<GainsTopic> r(sub, JointTopic{1});
  Received<GainsSample> got;
  ASSERT_TRUE(r.take_wait(got, 10s));
  EXPECT_EQ(got.value.version, 7u);
  EXPECT_EQ(got.value.k, (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_FALSE(r.take_wait(got, 300ms));  // joint 2's gains are on another topic
}

TEST_F(DdsTest, AlternativeProfilesDiscoverAndDeliver) {
  for (const char* profile : {"udp_only", "shm_only"}) {
    const int domain = std::string(profile) == "udp_only" ? 164 : 165;
    Participant a({"jointnet-test-a", domain, "", profile});
    Participant b({"jointnet-test-b", domain, "", profile});
    Writer<CommandTopic> w(a);
    Reader<CommandTopic> r(b);
    ASSERT_TRUE(w.wait_for_matched(1, 10s)) << profile;
    CommandSample c;
    c.joint_id = 1;
    c.u = 1.25;
    ASSERT_TRUE(w.write(c));
    Received<CommandSample> got;
    ASSERT_TRUE(r.take_wait(got, 5s)) << profile;
    EXPECT_EQ(got.value.u, 1.25);
  }
}

// Every transport x reliability choice of `jointnet bench latency` (participant profile + loop
// QoS variant): the created participant is localhost-only, the state/command endpoints get the
// variant's reliability and data sharing, the other topics keep theirs, and two participants of
// the choice discover each other and deliver (data sharing too: see Participant::loop_unkeyed_).
TEST_F(DdsTest, EveryBenchProfileIsLocalhostOnlyWithTheVariantsQos) {
  struct Choice {
    const char* profile;
    const char* variant;
    fdds::ReliabilityQosPolicyKind reliability;
    fdds::DataSharingKind data_sharing;
  };
  const Choice choices[] = {
      {"shm_only", "reliable", fdds::RELIABLE_RELIABILITY_QOS, fdds::OFF},
      {"shm_only", "best_effort", fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::OFF},
      {"udp_only", "reliable", fdds::RELIABLE_RELIABILITY_QOS, fdds::OFF},
      {"udp_only", "best_effort", fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::OFF},
      {"shm_only", "datasharing", fdds::RELIABLE_RELIABILITY_QOS, fdds::ON},
      {"shm_only", "datasharing_best_effort", fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::ON}};
  const int domains[] = {210, 211, 215, 216, 217, 218};  // the latency engineer's 210-219
  int next = 0;
  for (const Choice& c : choices) {
    const int domain = domains[next++];
    const std::string what = std::string(c.profile) + " / " + c.variant;
    SCOPED_TRACE(what);
    ParticipantOptions o;
    o.name = "jointnet-test-variant-a";
    o.domain = domain;
    o.profile = c.profile;
    o.qos_variant = c.variant;
    Participant a(o);
    o.name = "jointnet-test-variant-b";
    Participant b(o);
    const fdds::DomainParticipantQos& qos = a.native().get_qos();
    EXPECT_FALSE(qos.transport().use_builtin_transports);
    EXPECT_EQ(qos.transport().user_transports.size(), 1u);
    if (std::string(c.profile) == "udp_only")
      expect_loopback_udp(qos, what);
    else
      EXPECT_EQ(count_shm(qos), 1);
    EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
    EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
    EXPECT_EQ(a.qos_variant(), std::string(c.variant) == "reliable" ? "" : c.variant);

    Writer<StateTopic> w(a, JointTopic{1});
    Reader<StateTopic> r(b, JointTopic{1});
    Writer<GainsTopic> g(a, JointTopic{1});
    EXPECT_EQ(w.native().get_qos().reliability().kind, c.reliability);
    EXPECT_EQ(w.native().get_qos().data_sharing().kind(), c.data_sharing);
    EXPECT_EQ(r.native().get_qos().reliability().kind, c.reliability);
    EXPECT_EQ(r.native().get_qos().data_sharing().kind(), c.data_sharing);
    EXPECT_EQ(w.native().get_qos().history().depth, 4);
    EXPECT_EQ(g.native().get_qos().reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(g.native().get_qos().durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(g.native().get_qos().data_sharing().kind(), fdds::OFF);

    ASSERT_TRUE(w.wait_for_matched(1, 10s));
    ASSERT_TRUE(r.wait_for_matched(1, 10s));
    Received<StateSample> got;
    bool delivered = false;
    for (int attempt = 0; attempt < 20 && !delivered; ++attempt) {  // best effort may drop one
      StateSample s;
      s.joint_id = 1;
      s.tick = static_cast<std::uint64_t>(attempt);
      s.q = 0.5;
      ASSERT_TRUE(w.write(s));
      delivered = r.take_wait(got, 250ms);
    }
    ASSERT_TRUE(delivered);
    EXPECT_EQ(got.value.q, 0.5);
    EXPECT_EQ(got.value.joint_id, 1);
  }
}

TEST_F(DdsTest, UnknownQosVariantThrowsWithItsName) {
  ParticipantOptions o;
  o.name = "jointnet-test-bad-variant";
  o.domain = 219;
  o.qos_variant = "sometimes";
  try {
    Participant p(o);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("QoS variant 'sometimes'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("loop_writer.sometimes"), std::string::npos) << e.what();
  }
  // "reliable" = the default profiles; the environment is no channel for a variant (it travels on
  // the command line only, --qos-variant): a variable of the old name changes nothing.
  EXPECT_EQ(resolve_qos_variant("reliable"), "");
  EXPECT_EQ(resolve_qos_variant("best_effort"), "best_effort");
  setenv("JOINTNET_QOS_VARIANT", "sometimes", 1);
  o.qos_variant.clear();
  Participant p(o);
  EXPECT_EQ(p.qos_variant(), "");
  unsetenv("JOINTNET_QOS_VARIANT");
}

TEST(Notifier, WaitReturnsOnNotifyOrDeadline) {
  Notifier n;
  const auto g = n.generation();
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(n.wait_until(g, t0 + 20ms), g);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 20ms);
  std::thread t([&] { n.notify(); });
  EXPECT_NE(n.wait_until(g, std::chrono::steady_clock::now() + 10s), g);
  t.join();
}

}  // namespace
}  // namespace jointnet::dds
