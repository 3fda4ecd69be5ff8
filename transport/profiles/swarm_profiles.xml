<?xml version="1.0" encoding="UTF-8" ?>
<!-- QoS of the swarm's DDS traffic (Fast DDS 2.9 XML profiles). A robot's
     config names this file and one participant profile; transport applies
     the domain id, the partition (the swarm's name) and, when configured, a
     discovery server on top. Endpoint profiles are named after their topic.
       swarm.participant           the robot's network: UDPv4 (multicast
                                   discovery) and shared memory
       swarm.participant.loopback  nothing leaves this machine: shared memory
                                   and UDPv4 restricted to 127.0.0.1, discovery
                                   by unicast to 127.0.0.1 (runs outside a
                                   private network namespace)
       swarm.participant.loopback.udp  as .loopback without shared memory:
                                   every byte goes through the loopback
                                   interface (packet captures, qemu-user)
       swarm.participant.udp       UDPv4 only, no shared memory (robots in
                                   separate network namespaces on one host)
     Participants announce themselves every second and are dropped 3 s after
     they fall silent, so a killed robot leaves the membership within 3 s.
     Every profile names its transports, so that their buffers are set here:
     a shared-memory segment of 4 MiB with room for 4096 messages in each
     port, and UDP receive buffers of 4 MiB (the kernel caps them at
     net.core.rmem_max: README, "Rule sharing over DDS"). With Fast DDS's
     defaults (512 KiB, 512 messages, the kernel's 208 KiB) a process that
     falls behind for a moment drops messages, and the rules among them
     must wait for the writer's next heartbeat to be sent again. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>swarm.shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>swarm.udp.loopback</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- unicast discovery reaches participant ids 0..63 on 127.0.0.1 -->
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>swarm.udp</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="swarm.participant">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>swarm.shm</transport_id>
          <transport_id>swarm.udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="swarm.participant.loopback">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>swarm.shm</transport_id>
          <transport_id>swarm.udp.loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="swarm.participant.loopback.udp">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>swarm.udp.loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="swarm.participant.udp">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>swarm.udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- swarm/rules: the public rule set. Reliable and transient-local, so a
         late joiner gets the rules already published; each origin robot is
         one instance keeping its last 32 rules; bounded in every dimension.
         The writer announces what it holds every 200 ms (Fast DDS's default
         is 3 s), so a rule lost on the way is sent again while it is still
         among the 32: lock-step HIL runs 20-120 times real time, and its 32
         rules span well under 3 s of wall time. -->
    <data_writer profile_name="swarm/rules">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>32</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="swarm/rules">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- swarm/leader: each robot's arrival estimate, its latest one only. A
         robot publishes at least every 0.5 s; a reader that hears nothing of
         an instance for 1 s reports a missed deadline. -->
    <data_writer profile_name="swarm/leader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>1</sec></period></deadline>
      </qos>
    </data_writer>
    <data_reader profile_name="swarm/leader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>1</sec></period></deadline>
      </qos>
    </data_reader>

    <!-- swarm/state: pose, status and counters, best effort, the latest one;
         its writers' liveliness (asserted by the participant, lease 2 s)
         defines the swarm's membership. -->
    <data_writer profile_name="swarm/state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="swarm/state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>
  </profiles>
  <!-- No intraprocess delivery: several participants in one process (the
       simulator's robots) deadlock in Fast DDS 2.9's writer-liveliness
       protocol with it. SwarmNode sets the same in code. -->
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
