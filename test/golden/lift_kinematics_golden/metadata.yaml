rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 13262100176
  files:
  - duration:
      nanoseconds: 13262100176
    message_count: 2340
    path: lift_kinematics_golden.mcap
    starting_time:
      nanoseconds_since_epoch: 1797439130632898414
  message_count: 2340
  relative_file_paths:
  - lift_kinematics_golden.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797439130632898414
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1166
    topic_metadata:
      name: /lift_kinematics/reference
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: lift_kinematics_interfaces/msg/LiftReference
      type_description_hash: 
        RIHS01_033e2bd6c7845bde2878b5a73474fa1af90d130c598b85862448a7d33187a05b
  - message_count: 1165
    topic_metadata:
      name: /lift_kinematics/reference_velocity
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 9
    topic_metadata:
      name: /lift_kinematics/journey
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: lift_kinematics_interfaces/msg/Journey
      type_description_hash: 
        RIHS01_e3489475b5b0171b48e08982d13aa96c6850228f295dd24711ed905bc68ca18f
  version: 9
