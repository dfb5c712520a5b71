<?xml version="1.0" encoding="UTF-8" ?>
<!--
  jointnet QoS profiles (Fast DDS 2.9 XML). Every jointnet participant, reader and writer is created
  from a named profile in this file (see idl/README.md); no QoS is set in C++.

  Participants
    jointnet_default (the default profile): localhost only. UDPv4 restricted to 127.0.0.1
        (interfaceWhiteList) for discovery and data, no shared memory. No builtin transports, no
        multicast: discovery is unicast to the initial peer 127.0.0.1, probing
        maxInitialPeersRange participant ids per domain (the default, 4, is fewer than the plant +
        designer + n agents + recorder + tools that share a domain).
        Why no shared memory (session 8): Fast DDS 2.9's SHM transport guards each port (the
        receiving participant's queue, written by every sender) with a process-shared mutex that
        is not robust. A participant SIGKILLed, or stopped (SIGSTOP, a debugger), while it holds
        one (inside a send to a peer, or while its own receive thread wakes up) leaves it locked:
        every other sender to that port and the port's own reader then wait 1 s per attempt
        (Fast DDS builds Boost.Interprocess with a 1 s lock timeout), the port is torn down and
        rebuilt, and a lock timeout thrown in one of Fast DDS's threads can abort the peer
        (std::terminate). In jointnet that was a killed agent taking every joint's commands off
        the plant for >= 1 s, or freezing the plant's tick thread in its state write to the dead
        agent (NOTES.md, session 8; tests/integration/shm_kill_test.cpp). Over UDP a dead sender
        holds nothing its peers need.
    jointnet_coordinator, jointnet_swap_client: jointnet_default with other announcement
        settings (below); UDPv4 loopback only too.
    udp_only: the same transports as jointnet_default (kept for `jointnet bench latency
        transport udp` and scripts that name it).
    shm_udp: jointnet_default before session 8: shared memory for user data between processes
        of this host plus UDPv4 127.0.0.1 (discovery, and data to peers without SHM). Opt-in only
        (the nodes' profile option), with the risk above: a process killed or stopped mid-send
        stalls or aborts its peers.
    shm_only: shared memory only (discovery and data); no socket at all (the same risk).
    Liveliness (every participant profile): a lease of 1 s announced every 250 ms (the
        coordinator: every 50 ms), instead of Fast DDS's 20 s / 3 s: a participant that dies
        (kill -9, a crash) is dropped by its peers within about 1 s and its endpoints unmatch,
        which every Reader counts (ReaderHealth::writers_lost). Four announcements per lease
        leave room for a loaded machine; a false drop only unmatches until the next
        announcement (the plant's drive watchdog covers the gap).

  Readers and writers (one pair per topic; the name says the topic)
    state_* / command_*: RELIABLE, VOLATILE, KEEP_LAST 4 per joint (instance).
        Why reliable: lockstep needs every state and every command (the plant waits for all n
        commands of tick k, a lost one stalls the run until its timeout). On loopback there is no
        loss in the normal case, so reliability costs nothing on the data path (acks are off the
        critical path); a repaired loss arrives late and realtime mode counts it as a late command.
        Why KEEP_LAST 4: at most one sample per joint is outstanding per tick in lockstep; a few of
        slack absorb a slow reader in realtime without ever queueing stale history.
        VOLATILE: a late joiner must not receive old ticks.
        Deadline 5 ms (5 periods of the 1 kHz loop), writer and reader (a reader requesting a
        deadline matches only writers offering one at least as short): a plant or agent that
        stops is noticed by its peer's reader within 5 ms (AgentStatus.state_deadline_misses,
        PlantStatus.command_deadline_misses). Counted, never acted on: the plant's drive
        watchdog (jointnet-plant option watchdog-ms) decides the safe law. Fast DDS counts one miss per period while
        the writer stays silent (e.g. between the end of a run and the agents' stop) and starts
        counting with the first sample. A slow lockstep tick (> 5 ms) counts one too.
    gains_* / reference_* / commit_*: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per joint: an agent
        that starts (or restarts) late still gets the latest gains, reference and commit.
    status_*: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per joint: a tool that starts late sees the
        last status of every agent.
    swap_*: RELIABLE, VOLATILE, KEEP_LAST 8: `jointnet swap` requests and the designer's replies
        (a restarted designer never replays an old request).
  Data sharing is OFF in all of the above: user data between processes goes through the
  participant's transport (UDP loopback by default, SHM with shm_udp / shm_only), and the behaviour
  is the same for every type (data sharing would switch on only for plain types).

  Loop variants (the per-tick state and command topics only; the nodes' qos-variant option selects
  them, on the command line only: `jointnet bench latency` passes it to every process; see
  Participant::endpoint_profile). With a variant V set, the state and command readers/writers
  use loop_writer.V / loop_reader.V instead of state_* / command_* (the other topics keep their
  profiles). Without a variant (or V = reliable)
  nothing changes. Every participant of a run must use the same variant: a RELIABLE reader does
  not match a BEST_EFFORT writer.
    best_effort              BEST_EFFORT, otherwise as state_* / command_*.
    datasharing              RELIABLE with data sharing ON (JointState and JointCommand are plain,
                             fixed-size types; creation fails loudly if data sharing is impossible).
                             Fast DDS 2.9 refuses data sharing for keyed types, so with a data-sharing
                             variant the loop types are registered without their key (one joint per
                             topic: the key carries nothing there; see Participant::loop_unkeyed_).
    datasharing_best_effort  BEST_EFFORT with data sharing ON.
  Every variant keeps the 5 ms deadline of state_* / command_*.
  The transports of `jointnet bench latency`, option transport: shm = participant shm_only, udp =
  udp_only, datasharing = shm_only (discovery) + a datasharing* variant (data); with its secure flag,
  jointnet_default instead of shm_only (deploy/README.md: the secure handshake stall).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>jointnet_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>jointnet_shm</transport_id>
        <type>SHM</type>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <!-- deployment_* profiles only: UDPv4 on the deployment's own addresses (the placements'
             198.18.0.0/24 plan, deploy/placements/README.md). A process that has none of them (one
             started by mistake outside a deployment) binds to no real interface at all. -->
        <transport_id>deployment_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>198.18.0.2</address>
          <address>198.18.0.3</address>
          <address>198.18.0.10</address>
          <address>198.18.0.11</address>
          <address>198.18.0.21</address>
          <address>198.18.0.22</address>
          <address>198.18.0.23</address>
          <address>198.18.0.24</address>
          <address>198.18.0.25</address>
          <address>198.18.0.26</address>
          <address>198.18.0.27</address>
          <address>198.18.0.28</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>4</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <!-- containers_* profiles only: UDPv4 on the containers placement's addresses
             (deploy/placements/containers.yaml, 198.18.85.0/24). -->
        <transport_id>containers_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>198.18.85.2</address>
          <address>198.18.85.3</address>
          <address>198.18.85.10</address>
          <address>198.18.85.11</address>
          <address>198.18.85.21</address>
          <address>198.18.85.22</address>
          <address>198.18.85.23</address>
          <address>198.18.85.24</address>
          <address>198.18.85.25</address>
          <address>198.18.85.26</address>
          <address>198.18.85.27</address>
          <address>198.18.85.28</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>4</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <!-- ============================== participants ============================== -->
    <participant profile_name="jointnet_default" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>jointnet_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>1</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="jointnet_coordinator">
      <!-- jointnet_default, plus a 50 ms participant announcement period (instead of 250 ms):
           the designer node uses it (when the file has it), so that a short-lived `jointnet swap`
           client discovers the designer within 50 ms, 25 ms on average (Fast DDS 2.9 answers a
           new participant only with its next periodic announcement). Costs 20 small SPDP
           datagrams per second to each participant on loopback. (100 ms until session 11:
           bench/RESULTS.md, "the coordinator's announcements every 50 ms".) -->
      <rtps>
        <userTransports>
          <transport_id>jointnet_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>1</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>50000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="jointnet_swap_client">
      <!-- jointnet_default without initial peers: the one-shot `jointnet swap` client's
           participant (issue 14). It announces itself to no one at start, waits for the designer
           node's next periodic announcement (jointnet_coordinator: every 50 ms), and answers it
           at once; the designer then discovers the client after the client discovered it, so the
           designer's endpoint announcements reach a client that already knows it (Fast DDS 2.9
           drops them otherwise and repeats them only after the client's initial ACKNACK, 70 ms,
           or the next heartbeat, 1 s). Other participants discover it with their own periodic
           announcements (250 ms), which a swap does not need. -->
      <rtps>
        <userTransports>
          <transport_id>jointnet_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="udp_only">
      <rtps>
        <userTransports>
          <transport_id>jointnet_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>1</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="shm_udp">
      <!-- The default before session 8 (header: why it is no longer): shared memory for user data
           between processes of this host, UDPv4 127.0.0.1 for discovery. Opt-in only. -->
      <rtps>
        <userTransports>
          <transport_id>jointnet_shm</transport_id>
          <transport_id>jointnet_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>1</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="shm_only">
      <rtps>
        <userTransports>
          <transport_id>jointnet_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>1</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- ====================== deployments (deploy/placements/) ======================
         Used only when a deployment asks for them (a placement's `profile`, passed on every node's
         command line by `jointnet run` with a placement); never the default. One node per network
         namespace or container: shared memory is OFF (Fast DDS would otherwise take two
         participants with the same host id for "same host" and wait on SHM segments that never
         arrive), UDPv4 only, bound to the deployment's own addresses (deployment_udp), no
         multicast.
           deployment_server  the Discovery Server (fast-discovery-server, its -x FILE@deployment_server),
                              server id 0, listening on 198.18.0.2:11811. Lease 2 s announced
                              every 250 ms: a client drops a server that died without a goodbye
                              within 2 s; a restarted server has the same GUID prefix, and a client
                              that still holds the old one ignores it (`jointnet deploy
                              restart-discovery` stops it with SIGINT, its clean shutdown, or
                              waits out this lease; deploy/README.md). The clients' own lease
                              (10 s) is how long the server keeps a client that died.
           deployment_client  every node and the launcher: a CLIENT of that server
           deployment_peers   the fallback without a server: SIMPLE discovery by unicast to every
                              address of the plan (initial peers) -->
    <participant profile_name="deployment_server">
      <rtps>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <userTransports>
          <transport_id>deployment_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration>
              <sec>2</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>198.18.0.2</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="deployment_client">
      <rtps>
        <userTransports>
          <transport_id>deployment_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>198.18.0.2</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </clientAnnouncementPeriod>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- containers_server / containers_client: the same on the containers placement's network
         (deploy/placements/containers.yaml): server id 0 on 198.18.85.2:11811, containers_udp. -->
    <participant profile_name="containers_server">
      <rtps>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <userTransports>
          <transport_id>containers_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration>
              <sec>2</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>198.18.85.2</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="containers_client">
      <rtps>
        <userTransports>
          <transport_id>containers_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>198.18.85.2</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <clientAnnouncementPeriod>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </clientAnnouncementPeriod>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="deployment_peers">
      <rtps>
        <userTransports>
          <transport_id>deployment_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>198.18.0.3</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.10</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.11</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.21</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.22</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.23</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.24</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.25</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.26</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.27</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>198.18.0.28</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- ============================== state / command ============================== -->
    <data_writer profile_name="state_writer">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="state_reader">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_reader>

    <data_writer profile_name="command_writer">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="command_reader">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_reader>

    <!-- ============================== gains / reference / commit ============================== -->
    <data_writer profile_name="gains_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="gains_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_reader>

    <data_writer profile_name="reference_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="reference_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_reader>

    <data_writer profile_name="commit_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="commit_reader">
      <!-- heartbeatResponseDelay 0 (Fast DDS: 5 ms): an agent acknowledges a commit as soon as it
           has it, so the designer's commit acknowledgement time, which sizes the swaps' lead
           (issue 14), measures the delivery instead of this delay. -->
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- ============================== swap request / reply (issue 5) ==============================
      RELIABLE, VOLATILE: a designer that (re)starts must never replay an old swap request, and a
      client only wants the reply to its own request. KEEP_LAST 8: a few requests in flight. -->
    <data_writer profile_name="swap_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="swap_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
    </data_reader>

    <!-- ============================== status ============================== -->
    <data_writer profile_name="status_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="status_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_reader>
    <!-- The plant's and the designer node's status (jointnet/plant/status,
         jointnet/designer/status): one shared instance each, the latest kept for late joiners. -->
    <data_writer profile_name="node_status_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="node_status_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_reader>

    <!-- ============================== loop variants (state / command) ============================== -->
    <data_writer profile_name="loop_writer.best_effort">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="loop_reader.best_effort">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="loop_writer.datasharing">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>ON</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="loop_reader.datasharing">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>ON</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="loop_writer.datasharing_best_effort">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>ON</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="loop_reader.datasharing_best_effort">
      <qos>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>ON</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- ============================== ROS 2 bridge (jointnet-ros-bridge, ros/) ============================== -->
    <!-- rt/joint_states with ROS 2's default QoS for a topic (rmw_qos_profile_default: RELIABLE,
         VOLATILE, KEEP_LAST 10), so `ros2 topic echo`, PlotJuggler and RViz match with their
         defaults. The type (sensor_msgs::msg::dds_::JointState_) is unbounded: no data sharing,
         history memory that may grow. -->
    <data_writer profile_name="ros_joint_states_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ros_joint_states_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- The bridge's readers of the plant's jointnet/j<i>/state: BEST_EFFORT (matches the plant's
         RELIABLE writer) so that an observer never asks the plant for repairs or acknowledgements;
         a lost state only skips one message. -->
    <data_reader profile_name="ros_bridge_state_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_reader>
    <!-- Observers (`jointnet top`): the per-tick state and command topics BEST_EFFORT, so that
         watching never asks the plant or an agent for a repair; a lost sample is one less
         number on the screen. -->
    <data_reader profile_name="observer_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
    </data_reader>
  </profiles>
</dds>
