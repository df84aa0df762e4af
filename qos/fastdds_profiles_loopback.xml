<?xml version="1.0" encoding="UTF-8" ?>
<!-- P3-LOAM Fast DDS 2.9 profiles, LOOPBACK-ONLY variant used by the tests: traffic stays on
     127.0.0.1 and shared memory so parallel test runs never leak onto the network. The endpoint
     profiles below are identical to fastdds_profiles.xml (a unit test checks it). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>p3_shm</transport_id>
        <type>SHM</type>
        <!-- 8 MB segment: the 512 KB default cannot hold a 1.4 MB scan plus its history and
             loses clouds (measured); 8 MB holds several scans in flight. -->
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>p3_udp</transport_id>
        <type>UDPv4</type>
        <!-- 4 MB socket buffers: with the defaults a 1.4 MB scan (about 22 fragments)
             overflows the receive buffer and Cyclone to Fast DDS delivered 4 of 100 samples. -->
        <sendBufferSize>4194304</sendBufferSize>
        <!-- Same size on the receive side (needs net.core.rmem_max >= 4 MB, else capped). -->
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- Loopback only: no packet leaves the host during tests. -->
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- Unicast discovery probes the ports of participant ids 0..31 of 127.0.0.1 (default
             4): a test process creates many participants and their ids keep growing. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>p3_shm_only</transport_id>
        <type>SHM</type>
        <!-- 8 MB segment, see p3_shm. -->
        <segment_size>8388608</segment_size>
        <!-- Without UDP a whole 1.4 MB scan fits in one message: no fragmentation. -->
        <maxMessageSize>4194304</maxMessageSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Default: shared memory between processes of one host, UDP to other hosts and to
         Cyclone DDS (which has no Fast DDS shared memory). -->
    <participant profile_name="participant" is_default_profile="true">
      <rtps>
        <!-- Our transports replace the built-in ones (default 512 KB SHM, small buffers). -->
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- See the transport descriptors above. -->
        <userTransports><transport_id>p3_shm</transport_id>
                        <transport_id>p3_udp</transport_id></userTransports>
        <!-- A participant that died without saying so (SIGKILL, crash) is forgotten after 2.5 s
             (default 20 s; issue 13 target: a dead process noticed within 3 s): its restarted
             process is matched afresh instead of its data going to the dead one's locators,
             and reliable writers stop waiting for its acknowledgements. Announced every 0.5 s,
             5 announcements per lease, so a live but busy participant is not dropped. -->
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec><nanosec>500000000</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <!-- Unicast discovery on loopback (lo has no multicast): 127.0.0.1 ports of the
               first participants of the domain. -->
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- UDP only (no shared memory): the benchmark's UDP path, and the profile for graphs that
         must lose nothing when a reader is SIGKILLed (P3_PARTICIPANT=participant_udp): over
         shared memory a killed reader's port delayed the survivors by 0.2-0.9 s and cost 1-4
         clouds in 3 of 16 runs, over UDP 0 in 8 (docs/results/reliability.md, section 3). -->
    <participant profile_name="participant_udp">
      <rtps>
        <!-- Our transports replace the built-in ones (default 512 KB SHM, small buffers). -->
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- See the transport descriptors above. -->
        <userTransports><transport_id>p3_udp</transport_id></userTransports>
        <!-- A participant that died without saying so (SIGKILL, crash) is forgotten after 2.5 s
             (default 20 s; issue 13 target: a dead process noticed within 3 s): its restarted
             process is matched afresh instead of its data going to the dead one's locators,
             and reliable writers stop waiting for its acknowledgements. Announced every 0.5 s,
             5 announcements per lease, so a live but busy participant is not dropped. -->
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec><nanosec>500000000</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <!-- Unicast discovery on loopback (lo has no multicast): 127.0.0.1 ports of the
               first participants of the domain. -->
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- Shared memory only, unfragmented 1.4 MB messages: same-host pipelines, benchmark. -->
    <participant profile_name="participant_shm">
      <rtps>
        <!-- Our transports replace the built-in ones (default 512 KB SHM, small buffers). -->
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- See the transport descriptors above. -->
        <userTransports><transport_id>p3_shm_only</transport_id></userTransports>
        <!-- A participant that died without saying so (SIGKILL, crash) is forgotten after 2.5 s
             (default 20 s; issue 13 target: a dead process noticed within 3 s): its restarted
             process is matched afresh instead of its data going to the dead one's locators,
             and reliable writers stop waiting for its acknowledgements. Announced every 0.5 s,
             5 announcements per lease, so a live but busy participant is not dropped. -->
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec><nanosec>500000000</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- ===== Endpoint profiles: each name is used for both the writer and the reader, so the
         offered and requested QoS are equal and always match (DDS request/offer rules). ===== -->

    <!-- sensor_cloud: LiDAR scans, 60k-130k points, about 1.4 MB each at 10 Hz. -->
    <data_writer profile_name="sensor_cloud">
      <topic>
        <!-- Keep the last 4 scans (0.4 s): a slow reader loses the oldest scan instead of
             blocking the sensor, and memory stays bounded (4 x 1.4 MB). -->
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable: a scan is ~25 UDP fragments; without repair one lost fragment loses it. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block when the history is full. -->
          <max_blocking_time><sec>0</sec><nanosec>200000000</nanosec></max_blocking_time>
        </reliability>
        <!-- Volatile: a late joiner wants the next scan, not old ones. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- 10 Hz sensor: 5 missed periods (0.5 s) tell the consumer that scans stopped. -->
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <!-- Automatic liveliness: a crashed producer is noticed after 2 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: the sample is sent in write(), no extra thread hop (lower latency). -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Heartbeat every 50 ms so a lost fragment is repaired within one scan period. -->
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <!-- The type is unbounded: buffers grow to the largest scan and are then reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_cloud">
      <topic>
        <!-- Same depth as the writer: absorbs a short stall of the consumer (0.4 s). -->
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
      </topic>
      <qos>
        <!-- Must equal the writer's (reliable reader needs a reliable writer). -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Volatile: only new scans. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Requested deadline equal to the offered one: missed after 0.5 s without a scan. -->
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <!-- Requested lease equal to the offered one: a dead producer is noticed after 2 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded type: reader buffers grow to the largest scan and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- sensor_cloud_lossless: like sensor_cloud, but a full history blocks the writer instead
         of dropping the oldest scan, so a replay "as fast as the slowest reliable reader" loses
         nothing (p3_play in max mode, p3_dds_bench keep-all rows). Readers must use it too. -->
    <data_writer profile_name="sensor_cloud_lossless">
      <topic>
        <!-- Keep all: a sample leaves the history only when every reader acknowledged it. -->
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <!-- At most 8 scans (11.5 MB) in flight: write() blocks when they are unacknowledged. -->
        <resourceLimitsQos><max_samples>8</max_samples></resourceLimitsQos>
      </topic>
      <qos>
        <!-- Reliable, and write() may block up to 1 s for a slow reader (flow control). -->
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec><nanosec>0</nanosec></max_blocking_time>
        </reliability>
        <!-- Transient-local, not volatile: a Fast DDS 2.9 volatile keep-all writer drops acked
             samples at once, and when an acknack empties its history a blocked write() fails
             (StatefulWriter::check_acked_status sets may_remove_change_ = 1, remove_min_change()
             finds nothing): 9-20 of 200 scans were never sent. The readers stay volatile. -->
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <!-- As sensor_cloud: 0.5 s without a scan is missed. -->
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <!-- As sensor_cloud: a dead producer is noticed after 2 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: no extra thread hop. -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Fast heartbeats: acknowledgments free the history quickly. -->
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
      </times>
      <!-- Unbounded type: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_cloud_lossless">
      <topic>
        <!-- Keep all: a sample stays until the application took it. -->
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <!-- A full reader history refuses new samples, which throttles the writer. -->
        <resourceLimitsQos><max_samples>8</max_samples></resourceLimitsQos>
      </topic>
      <qos>
        <!-- Must equal the writer's. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Volatile. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- As sensor_cloud. -->
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <!-- As sensor_cloud. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded type: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- gnss_epoch: one receiver epoch (1-10 Hz, a few kB). Every epoch matters for RAIM/PPP. -->
    <data_writer profile_name="gnss_epoch">
      <topic>
        <!-- 10 epochs (10 s at 1 Hz) cover a consumer stall without unbounded memory. -->
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable: a lost epoch breaks phase continuity for PPP. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block when the history is full. -->
          <max_blocking_time><sec>0</sec><nanosec>200000000</nanosec></max_blocking_time>
        </reliability>
        <!-- Volatile: past epochs are not replayed to late joiners. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Receivers run at >= 1 Hz: 2 s without an epoch means the source stopped. -->
        <deadline><period><sec>2</sec><nanosec>0</nanosec></period></deadline>
        <!-- Automatic liveliness: a crashed producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>1</sec><nanosec>0</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: small samples, lowest latency without an extra thread. -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Heartbeat every 200 ms: a lost epoch is repaired well before the next one. -->
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
      <!-- Unbounded type (sequence of satellites): buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="gnss_epoch">
      <topic>
        <!-- Same depth as the writer. -->
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <!-- Must equal the writer's. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Only new epochs. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Missed after 2 s without an epoch: the consumer reports STALE. -->
        <deadline><period><sec>2</sec><nanosec>0</nanosec></period></deadline>
        <!-- A dead producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded type: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- latched_state: ephemerides (keyed by satellite), T_map_enu, the map. The newest value of
         each instance must reach readers that join later. -->
    <data_writer profile_name="latched_state">
      <topic>
        <!-- Last value per instance (per satellite for ephemerides) is the state. -->
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- Up to 256 instances: all satellites of all systems (GPS 32, GLO 27, GAL 36,
               BDS 63, QZS 10, SBAS) with margin. -->
          <max_instances>256</max_instances>
          <!-- One sample per instance, matching the depth. -->
          <max_samples_per_instance>1</max_samples_per_instance>
          <!-- max_instances x max_samples_per_instance. -->
          <max_samples>256</max_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- Reliable: a missing ephemeris removes a satellite from every solution. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block. -->
          <max_blocking_time><sec>0</sec><nanosec>200000000</nanosec></max_blocking_time>
        </reliability>
        <!-- Transient local: the writer keeps the last value per instance for late joiners. -->
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <!-- Fast DDS serves late joiners from the writer history above; the Cyclone peer sets
             the same keep-last 1 on its durability service (Cyclone uses that one). -->
        <!-- No deadline: state changes rarely (ephemerides every 2 h); liveliness covers a dead
             producer. -->
        <!-- Automatic liveliness: a crashed producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>1</sec><nanosec>0</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: no extra thread hop. -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Heartbeat every 200 ms so late joiners get the state quickly. -->
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
      <!-- Unbounded types (the map cloud): buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched_state">
      <topic>
        <!-- Last value per instance. -->
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- All satellites with margin, as the writer. -->
          <max_instances>256</max_instances>
          <!-- One sample per instance. -->
          <max_samples_per_instance>1</max_samples_per_instance>
          <!-- max_instances x max_samples_per_instance. -->
          <max_samples>256</max_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- Must equal the writer's. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Transient local: ask the writer for the values published before we joined. -->
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <!-- A dead producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- output: solutions and poses (1-10 Hz, small), map requests. -->
    <data_writer profile_name="output">
      <topic>
        <!-- 20 samples (2 s at 10 Hz) absorb a consumer stall. -->
        <historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable: the fusion backend and the evaluation need every output. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block. -->
          <max_blocking_time><sec>0</sec><nanosec>200000000</nanosec></max_blocking_time>
        </reliability>
        <!-- Volatile: outputs are a stream, not a state. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Outputs come at >= 1 Hz: 2 s of silence means the producer is stuck. -->
        <deadline><period><sec>2</sec><nanosec>0</nanosec></period></deadline>
        <!-- Automatic liveliness: a crashed producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>1</sec><nanosec>0</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: lowest latency for small samples. -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Heartbeat every 200 ms: quick repair of a lost output. -->
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="output">
      <topic>
        <!-- Same depth as the writer. -->
        <historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos>
      </topic>
      <qos>
        <!-- Must equal the writer's. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Only new outputs. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Missed after 2 s without an output. -->
        <deadline><period><sec>2</sec><nanosec>0</nanosec></period></deadline>
        <!-- A dead producer is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- status: ComponentStatus from every process, once per second. -->
    <data_writer profile_name="status">
      <topic>
        <!-- 5 reports: enough for a recorder that starts a little late or stalls. -->
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable: status is recorded and turned into timing tables. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block. -->
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <!-- Volatile: old reports are not replayed. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Reports come every 1 s: 3 s without one means the component hangs. -->
        <deadline><period><sec>3</sec><nanosec>0</nanosec></period></deadline>
        <!-- Automatic liveliness: a crashed component is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>1</sec><nanosec>0</nanosec></announcement_period>
        </liveliness>
        <!-- Synchronous: tiny samples, no extra thread. -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <!-- Unbounded type (sequences of stages/counters): buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="status">
      <topic>
        <!-- Same depth as the writer. -->
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      </topic>
      <qos>
        <!-- Must equal the writer's. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <!-- Only new reports. -->
        <durability><kind>VOLATILE</kind></durability>
        <!-- Missed after 3 s without a report: the component hangs. -->
        <deadline><period><sec>3</sec><nanosec>0</nanosec></period></deadline>
        <!-- A dead component is noticed after 3 s. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <!-- Unbounded type: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- ros2_default: ROS 2's rmw_qos_profile_default, for rt/... topics shared with ROS 2
         nodes (p3_ros2_bridge outputs; the SLAM node with its ros2-reliable option). -->
    <data_writer profile_name="ros2_default">
      <topic>
        <!-- Keep last 10: ROS 2's default depth. -->
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable, volatile: ROS 2's defaults, which every ROS 2 subscriber matches. -->
        <reliability>
          <kind>RELIABLE</kind>
          <!-- Bound on how long write() may block (rmw_fastrtps: 100 ms). -->
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <!-- Synchronous: what rmw_fastrtps uses for small samples (lowest latency). -->
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <!-- Unbounded types (Path, PointCloud2): buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ros2_default">
      <topic>
        <!-- Keep last 10: ROS 2's default depth. -->
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
      </topic>
      <qos>
        <!-- Reliable, volatile: ROS 2's defaults. -->
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- ros2_sensor_data: ROS 2's rmw_qos_profile_sensor_data (drivers' PointCloud2). -->
    <data_writer profile_name="ros2_sensor_data">
      <topic>
        <!-- Keep last 5: ROS 2's sensor-data depth. -->
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      </topic>
      <qos>
        <!-- Best effort: a late scan is worth less than the next one. -->
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="ros2_sensor_data">
      <topic>
        <!-- Keep last 5: ROS 2's sensor-data depth. -->
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
      </topic>
      <qos>
        <!-- Best effort: matches both best-effort and reliable writers. -->
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- Unbounded types: buffers grow once and are reused. -->
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
