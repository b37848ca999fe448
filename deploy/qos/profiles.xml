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
  Used on one host and for tests. The multi-host profiles (discovery server, no multicast) live in
  deploy/qos/field-profiles.xml.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="ipt_participant" is_default_profile="true">
    <rtps>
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
</profiles>
