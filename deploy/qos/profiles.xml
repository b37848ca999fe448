<?xml version="1.0" encoding="UTF-8"?>
<!--
  QoS roles of the IPT alignment system (one file; an operator may replace it).
  Components create every writer/reader by role profile name:
    stream_*      best effort, keep last 5, deadline 1 s: high-rate signals where the newest sample
                  is all that matters and a silent source must be noticed.
    command_*     reliable, volatile, keep last 32: every command has an id and is answered, so a lost
                  sample is retried by the requester and a duplicate is harmless. Fast heartbeats
                  (100 ms, not the 3 s default) so a lost sample is repaired within a few hundred ms.
    state_*       reliable, transient local, keep last 1 per instance: a late joiner sees the current
                  state of every vehicle/node at once.
    record_*      reliable, transient local, keep last 32 per vehicle: one sample per finished
                  mission, so a monitor that was down misses none of the last 32.
    field_link_*  reliable, transient local, keep last 64: data that crosses the slow lossy radio
                  backhaul; faster heartbeats and NACK responses, bounded history.
  Resource limits: Fast DDS allows only 10 keyed instances per reader/writer by default, which
  would hide the 11th vehicle or node from a fleet monitor; every role states its instance bound
  (state: 4096 vehicles/nodes, stream, command and field link: 1024 each) explicitly; the
  command bound counts nodes too, since NodeDataAck is keyed by node (tests/dds/instances_test.sh).
  Two sets of the same roles live in this one file, chosen per process by the command-line option qos-set (or
  $IPT_QOS_SET), never by editing code:
    (default)  one host and the tests: simple discovery, shared memory + UDP; names as above.
    field      the multi-host field deployment: discovery server, no multicast, UDP only, tuned
               for a lossy backhaul; every name prefixed "field:" (field:ipt_participant,
               field:command_writer, ...). Its own notes are at the start of that section.
    secure     the default set with DDS-Security on every participant (PKI-DH, Access-Permissions,
               AES-GCM-GMAC; identities from deploy/security/make-pki.sh), names prefixed "secure:".
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <!-- UDPv4 only. No shared memory: the hosts are separate machines, and in the namespace tests
         SHM would bypass the (lossy) network between namespaces on one kernel. maxMessageSize
         1400 keeps every datagram below a typical tunnel/radio MTU: an IP-fragmented 64 kB
         datagram is lost whenever any fragment is, whereas RTPS DATA_FRAGs are repaired one by one. -->
    <transport_descriptor>
      <transport_id>field_udp</transport_id>
      <type>UDPv4</type>
      <maxMessageSize>1400</maxMessageSize>
      <sendBufferSize>262144</sendBufferSize>
      <receiveBufferSize>262144</receiveBufferSize>
      <non_blocking_send>true</non_blocking_send>
    </transport_descriptor>
    <!-- One host: UDPv4 only, no shared memory. Fast DDS 2.9.1's SHM transport does not survive a
         participant killed with SIGKILL: the restarted process reuses the dead one's SHM port and,
         under load, neither discovers its peers nor is discovered (eProsima/Fast-DDS#4728, fixed
         after 2.9; tests/system/fault_mission_restart_test.sh hit it in 2 runs of 5 on a loaded
         machine). Any process may be killed at any moment, so the default set does without it. -->
    <transport_descriptor>
      <transport_id>host_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="ipt_participant" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>host_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>10</sec></leaseDuration>
          <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>

  <data_writer profile_name="stream_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>1</sec></period></deadline>
    </qos>
  </data_writer>
  <data_reader profile_name="stream_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>1</sec></period></deadline>
    </qos>
  </data_reader>

  <data_writer profile_name="command_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="command_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <data_writer profile_name="state_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="state_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- record: one sample per finished mission (its final MissionStatus on ipt/MissionRecord),
       reliable, transient local, keep last 32 per vehicle: a fleet monitor that was down while a
       vehicle ran several missions gets every one of the last 32 when it comes back (the state
       topic keeps only the newest). 256 vehicles x 32 records. -->
  <data_writer profile_name="record_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="record_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <data_writer profile_name="field_link_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>10000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="field_link_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>10000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- ======================= QoS set "field" ======================= -->
  <!--
    QoS roles for the multi-host field deployment (vehicle, gantry controller, field gateway, fleet
    office) over a slow, lossy backhaul with no reliable multicast. Same profile names as
    the default set, prefixed "field:", so a component switches with the option `qos-set field` (or
    IPT_QOS_SET=field) and no code change.
  
    Discovery goes through a Fast DDS discovery server on the fleet host (deploy/systemd/
    ipt-discovery-server.sh, started by deploy/field.yaml and ipt-discovery.service). Its address
    and port come from the site file (IPT_DS_ADDRESS, IPT_DS_PORT of deploy/site.env, exported by
    the option site): every participant replaces the RemoteServer locator below with them when it is
    created (components/common/src/dds.cpp), and refuses to start (78) when they are missing or
    unroutable. The 10.77.0.4:11811 below is only the placeholder; this file needs no per-site edit.
  
    Numbers were chosen for a link that loses ~30 % of datagrams in bursts, with a round trip of a
    few ms to a few hundred ms: the repair of a lost sample costs about one heartbeat period plus one
    NACK round trip, so the heartbeat period sets the tail latency of everything reliable.
  
    Resource limits: Fast DDS allows only 10 keyed instances per reader/writer by default. Every role
    bounds its instances explicitly, as the default set does (state: 4096 vehicles/nodes;
    stream, command, field link: 1024), because NodeStatus, ReceiverSample, NodeData and NodeDataAck
    are keyed by node: an archive that acknowledges every node on one writer fell silent at the
    11th node before (tests/dds/instances_test.sh runs each role with 300 keys).
  -->


  <participant profile_name="field:ipt_participant">
    <rtps>
      <userTransports><transport_id>field_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <!-- Multicast is not carried by the field radios/VPN: none at all. Explicit unicast lists
           replace Fast DDS's default locators, which add a metatraffic multicast locator
           (239.255.0.1, port 7400 + 250 x domain) that every participant joins on every
           interface, even a discovery-server CLIENT. An empty address = every local interface;
           port 0 = the well-known unicast port of the domain and participant id (metatraffic
           7410, user 7411, + 250 x domain + 2 x participant id). The multicast lists stay empty.
           tests/field/field_netns_no_multicast_test.sh counts 0 packets to 224.0.0.0/4. -->
      <defaultUnicastLocatorList><locator><udpv4/></locator></defaultUnicastLocatorList>
      <builtin>
        <metatrafficUnicastLocatorList><locator><udpv4/></locator></metatrafficUnicastLocatorList>
        <!-- Nor for the builtin endpoints' traffic once matched (unicast locators only). -->
        <avoid_builtin_multicast>true</avoid_builtin_multicast>
        <discovery_config>
          <!-- CLIENT of the discovery server: all discovery traffic is unicast to/from it. -->
          <discoveryProtocol>CLIENT</discoveryProtocol>
          <discoveryServersList>
            <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
              <metatrafficUnicastLocatorList>
                <!-- replaced by IPT_DS_ADDRESS:IPT_DS_PORT of the site file -->
                <locator><udpv4><address>10.77.0.4</address><port>11811</port></udpv4></locator>
              </metatrafficUnicastLocatorList>
            </RemoteServer>
          </discoveryServersList>
          <!-- Ping the server every 500 ms until it answers (default 450 ms): on a lossy link the
               first pings are often lost; this bounds start-up discovery to a few seconds. -->
          <clientAnnouncementPeriod><sec>0</sec><nanosec>500000000</nanosec></clientAnnouncementPeriod>
          <!-- Announcements for slow discovery: 5 quick announcements 200 ms apart at start-up so a
               30 % loss still gets one through within ~1 s (P(all 5 lost) = 0.3^5 = 0.2 %). -->
          <initialAnnouncements>
            <count>5</count>
            <period><sec>0</sec><nanosec>200000000</nanosec></period>
          </initialAnnouncements>
          <!-- A peer is declared gone after 20 s of silence; it announces every 2 s, so ten
               consecutive announcements must be lost before a live peer is dropped by mistake
               (0.3^10 ~ 6e-6), while a dead one is noticed well within a mission step. -->
          <leaseDuration><sec>20</sec></leaseDuration>
          <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>

  <!-- stream: newest sample wins; never repaired, so best effort. Deadline 5 s (not 1 s as on one
       host): ReceiverSample crosses the radio at the node's report period; a deadline miss still
       flags a source that went silent. -->
  <data_writer profile_name="field:stream_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>5</sec></period></deadline>
    </qos>
  </data_writer>
  <data_reader profile_name="field:stream_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>5</sec></period></deadline>
    </qos>
  </data_reader>

  <!-- command: reliable, volatile, answered by id (requesters retry with the same id, so a
       duplicate is harmless). Heartbeat 100 ms instead of the 3 s default: with 30 % loss the
       p95 delivery needs about three repair rounds, ~3 x (100 ms + RTT) < 1 s (measured by
       tests/field: test_field_qos_latency). NACKs answered at once (nackResponseDelay 0) and
       readers answer heartbeats at once: on a lossy link waiting to batch only adds latency.
       Lifespan 5 s: a setpoint (MOVE_TO, a measurement request, an ack) older than that is
       stale; after an outage it must not be executed late; the requester has retried by then.
       Depth 32 bounds memory; commands are sparse (one per gantry move). -->
  <data_writer profile_name="field:command_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability>
        <kind>RELIABLE</kind>
        <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
      </reliability>
      <durability><kind>VOLATILE</kind></durability>
      <lifespan><duration><sec>5</sec></duration></lifespan>
    </qos>
    <times>
      <initialHeartbeatDelay><sec>0</sec><nanosec>5000000</nanosec></initialHeartbeatDelay>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      <nackSupressionDuration><sec>0</sec><nanosec>0</nanosec></nackSupressionDuration>
    </times>
  </data_writer>
  <data_reader profile_name="field:command_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <lifespan><duration><sec>5</sec></duration></lifespan>
    </qos>
    <times>
      <initialAcknackDelay><sec>0</sec><nanosec>5000000</nanosec></initialAcknackDelay>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- state: reliable, transient local, last value per instance so a late joiner or a peer back
       from an outage gets the current state at once. Heartbeat 200 ms (state changes matter less
       urgently than commands, and there is one per instance). Liveliness AUTOMATIC with a 6 s
       lease: a writer process that dies or is cut off is reported to readers
       (on_liveliness_changed) within 6 s, the "silent peer becomes a clear fault" rule. -->
  <data_writer profile_name="field:state_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability>
        <kind>RELIABLE</kind>
        <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
      </reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
      <liveliness>
        <kind>AUTOMATIC</kind>
        <lease_duration><sec>6</sec></lease_duration>
        <announcement_period><sec>2</sec></announcement_period>
      </liveliness>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="field:state_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
      <liveliness>
        <kind>AUTOMATIC</kind>
        <lease_duration><sec>6</sec></lease_duration>
      </liveliness>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- record: one sample per finished mission (its final MissionStatus on ipt/MissionRecord),
       reliable, transient local, keep last 32 per vehicle: a fleet monitor that was down while a
       vehicle ran several missions gets every one of the last 32 when it comes back (the state
       topic keeps only the newest). 256 vehicles x 32 records. -->
  <data_writer profile_name="field:record_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="field:record_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- field link (NodeData): every sample matters, so KEEP_ALL, but bounded by explicit resource
       limits (1024 nodes x 64 chunks = 65536 samples of at most a few hundred bytes; Fast DDS
       requires max_samples >= instances x per-instance): a long outage must not grow memory. When
       the limit is hit, write() blocks at most 100 ms and then fails; the bridge keeps the data in
       its SQLite custody store and republishes it later, so nothing is lost and the bridge loop is
       never stalled. Transient local: a fleet reader that reconnects gets what is still queued.
       Heartbeat 250 ms: chunks come at radio pace (seconds), so this is cheap and repairs a loss
       well before the next chunk. -->
  <data_writer profile_name="field:field_link_writer">
    <topic>
      <historyQos><kind>KEEP_ALL</kind></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability>
        <kind>RELIABLE</kind>
        <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
      </reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>250000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="field:field_link_reader">
    <topic>
      <historyQos><kind>KEEP_ALL</kind></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_reader>

  <!-- ======================= QoS set "secure" ======================= -->
  <!--
    The one-host set (the default's transports, simple discovery and roles, names prefixed
    "secure:") with DDS-Security on the participant: Fast DDS's built-in plugins DDS:Auth:PKI-DH
    (every participant proves an identity signed by our identity CA), DDS:Access:Permissions (the
    signed governance and a signed permissions document per identity say what it may publish and
    subscribe) and DDS:Crypto:AES-GCM-GMAC (encryption and MACs as the governance asks). Run a
    component with `qos-set secure` (or IPT_QOS_SET=secure) and two environment variables:
      IPT_SEC_DIR       the directory deploy/security/make-pki.sh filled (absolute path)
      IPT_SEC_IDENTITY  this process's identity in it, INSTANCE/COMPONENT, e.g. vehicle-1/estimator
    The ${...} below are expanded from the environment when the participant is created (Fast DDS
    2.12+ expands them in the XML itself; 2.9.1 does not, so ipt::dds::Participant does it for
    property values); an unset one refuses to start (78) naming it. docs/security.md has the threat
    model, the provisioning and the revocation procedure.
  -->
  <participant profile_name="secure:ipt_participant">
    <rtps>
      <userTransports><transport_id>host_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>10</sec></leaseDuration>
          <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
      <propertiesPolicy>
        <properties>
          <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${IPT_SEC_DIR}/ca/identity_ca.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${IPT_SEC_DIR}/${IPT_SEC_IDENTITY}/cert.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${IPT_SEC_DIR}/${IPT_SEC_IDENTITY}/key.pem</value></property>
          <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${IPT_SEC_DIR}/ca/permissions_ca.pem</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${IPT_SEC_DIR}/governance.p7s</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${IPT_SEC_DIR}/${IPT_SEC_IDENTITY}/permissions.p7s</value></property>
          <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
        </properties>
      </propertiesPolicy>
    </rtps>
  </participant>

  <data_writer profile_name="secure:stream_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>1</sec></period></deadline>
    </qos>
  </data_writer>
  <data_reader profile_name="secure:stream_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>5120</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>5</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>BEST_EFFORT</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
      <deadline><period><sec>1</sec></period></deadline>
    </qos>
  </data_reader>

  <data_writer profile_name="secure:command_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="secure:command_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>32768</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <data_writer profile_name="secure:state_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="secure:state_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>4096</max_samples>
        <max_instances>4096</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <!-- record: one sample per finished mission (its final MissionStatus on ipt/MissionRecord),
       reliable, transient local, keep last 32 per vehicle: a fleet monitor that was down while a
       vehicle ran several missions gets every one of the last 32 when it comes back (the state
       topic keeps only the newest). 256 vehicles x 32 records. -->
  <data_writer profile_name="secure:record_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="secure:record_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>8192</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>32</max_samples_per_instance>
        <allocated_samples>32</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>

  <data_writer profile_name="secure:field_link_writer">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>10000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="secure:field_link_reader">
    <topic>
      <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      <resourceLimitsQos>
        <max_samples>65536</max_samples>
        <max_instances>1024</max_instances>
        <max_samples_per_instance>64</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>10000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
