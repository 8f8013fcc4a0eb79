# Defaults of the lift_kinematics node: the only place they live.
# Run with:  tools/run_node.sh   (= lift_kinematics_node --ros-args --params-file config/lift_kinematics.yaml)
#
# `/**:` matches every node name, so these values also apply to a node renamed at launch
# (`--ros-args -r __node:=car_2`) or pushed into a namespace. To give one node its own values,
# add a block keyed by its fully qualified name (e.g. `/car_2:`) below this one.
/**:
  ros__parameters:
    # The paper's worked example (Peters, section 3.3): v = 2.5 m/s, a = 1 m/s^2, j = 2 m/s^3.
    max_velocity: 2.5        # v: velocity limit (m/s)
    max_acceleration: 1.0    # a: acceleration limit (m/s^2)
    max_jerk: 2.0            # j: jerk limit (m/s^3)
    publish_rate: 100.0      # rate of the streamed LiftReference set-points (Hz)
    sample_period: 0.01      # default period of the samples PlanJourney returns (s)
    max_samples: 100000      # PlanJourney refuses to return more samples than this
    start_position: 0.0      # absolute car position before the first journey (m)
    frame_id: "lift_shaft"   # header.frame_id of published messages
    # Outputs for simulators and ros2_control (README: "Simulators and ros2_control").
    joint_name: "lift_car_joint"     # joint of ~/joint_trajectory, ~/joint_states (urdf/)
    publish_joint_trajectory: true   # ~/joint_trajectory, one per journey (transient local)
    publish_joint_states: true       # ~/joint_states at publish_rate
    publish_velocity_command: true   # ~/velocity_command at publish_rate; 0 when off/at exit
    publish_markers: true            # ~/markers for RViz, about 10 Hz
