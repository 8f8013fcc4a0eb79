rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 4385748795
  files:
  - duration:
      nanoseconds: 4385748795
    message_count: 898
    path: lift_kinematics_golden.mcap
    starting_time:
      nanoseconds_since_epoch: 1797177111799059076
  message_count: 898
  relative_file_paths:
  - lift_kinematics_golden.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797177111799059076
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 448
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
  - message_count: 447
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
  - message_count: 3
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
        RIHS01_43d3a068625c531678ebdb96e08f73b0acc944843ccf9c710f094a5fd485cba2
  version: 9
