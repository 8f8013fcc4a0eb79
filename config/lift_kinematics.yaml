# Parameters of the lift_kinematics node, each with its default. Every parameter is written in
# one table, lift_kinematics/car/parameters.py (type, default, range, unit, description), and
# test/ros/test_parameters.py checks that this file holds exactly its defaults: change both.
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
    # Four jerks and a deceleration limit, as lift drives are tuned (docs/four_jerks.md):
    # each 0 = as max_jerk (a jerk, at most max_jerk) or max_acceleration (the deceleration).
    # E.g. a gentle start: jerk_start: 0.5, jerk_stop: 0.8. Requests may ask for less, never more.
    jerk_start: 0.0          # j1: jerk raising the acceleration from rest, "Acc ini jerk" (m/s^3)
    jerk_end_accel: 0.0      # j2: jerk ending the acceleration at the peak speed, "Acc end jerk" (m/s^3)
    jerk_start_decel: 0.0    # j3: jerk starting the deceleration, "Dec ini jerk" (m/s^3)
    jerk_stop: 0.0           # j4: jerk ending the deceleration at the stop, "Dec end jerk" (m/s^3)
    max_deceleration: 0.0    # b: deceleration limit (m/s^2)
    publish_rate: 100.0      # rate of the streamed LiftReference set-points (Hz)
    sample_period: 0.01      # default period of the samples PlanJourney returns (s)
    max_samples: 100000      # PlanJourney refuses to return more samples than this
    frame_id: "lift_shaft"   # header.frame_id of published messages
    # The building: a small example of a dozen floors, a basement and a taller ground floor
    # (4.5 m, the other storeys 3.5 m). Heights are the car's positions at each landing in
    # the shaft frame (m, strictly ascending); the lowest and highest bound the car's travel.
    # YAML traps (a wrong type ends the node with a FATAL line that names the parameter, the
    # value and the type it needs):
    # - quote every floor name: 1 unquoted is an integer, and a list mixing 'G' and 1 is
    #   refused by the ROS YAML parser ("Sequence should be of same type");
    # - write every height as a float (3.0, not 3): a list mixing 0 and 3.5 is refused by
    #   the same parser (a list of whole numbers only, [0, 3, 6], is taken as metres).
    # `floor_names: []` with `floor_heights: []` and `initial_floor: ''` is a car with no
    # floors: an unbounded shaft, and every ~/go_to_floor goal is refused (in a params file of
    # your own, or as -p floor_names:=[] -p floor_heights:=[] -p initial_floor:='').
    floor_names: ['B1', 'G', '1', '2', '3', '4', '5', '6', '7', '8', '9', '10']
    floor_heights: [-4.0, 0.0, 4.5, 8.0, 11.5, 15.0, 18.5, 22.0, 25.5, 29.0, 32.5, 36.0]
    initial_floor: 'G'       # the car rests at this floor's height at start-up
    # start_position (m) re-homes the car at rest (`ros2 param set`, inside the shaft). It is
    # not set here: at start-up give it only with initial_floor: '' (to start between
    # floors); given with an initial_floor of another height, the node refuses to start.
    # The door (car and landing door together), CLOSED at start-up. Typical times of a
    # two-panel side-opening door 800 mm wide (lift traffic analysis: CIBSE Guide D, Barney's
    # Elevator Traffic Handbook); 0 to 3600 s. `lift-kinematics table --config` uses them.
    door_open_time: 2.5      # s from fully closed to fully open
    door_close_time: 3.0     # s from fully open to fully closed
    # The power door (docs/node.md, "The door as a motion"): door_width > 0 moves its panels
    # on Peters journeys under the door limits (RMF's simulated lift doors: 0.3 m/s,
    # 0.1 m/s^2), and the door times above are then the motion's (left as they are here,
    # or given as the motion's duration). 0: the timed door.
    door_width: 0.0            # m, the clear opening
    door_type: "center"        # center: two panels of door_width / 2; side: one panel
    door_max_velocity: 0.3     # m/s
    door_max_acceleration: 0.1 # m/s^2
    door_max_jerk: 0.2         # m/s^3 (a / j = 0.5 s, the paper's example's ratio)
    # Outputs for simulators and ros2_control (docs/ros2_control.md).
    joint_name: "lift_car_joint"     # joint of ~/joint_trajectory, ~/joint_states (urdf/)
    publish_joint_trajectory: true   # ~/joint_trajectory, one per journey (transient local)
    publish_joint_states: true       # ~/joint_states at publish_rate
    publish_velocity_command: true   # ~/velocity_command at publish_rate; 0 when off/at exit
    publish_markers: true            # ~/markers for RViz, about 10 Hz
    # Open-RMF (docs/rmf.md): the lift's name to serve /lift_requests and publish /lift_states
    # under; '' leaves RMF off (rmf_lift_msgs is then not needed).
    rmf_lift_name: ""
    # The measured car (docs/node.md): the node follows the car it drives. Off ('') the node is
    # open-loop, as before. With a sensor_msgs/JointState topic (e.g. /joint_states of a
    # simulator or of joint_state_broadcaster; never this node's own ~/joint_states) the node
    # waits at start-up for joint_name's first measurement and rests the reference exactly
    # there (initial_floor is then ignored, start_position refused).
    measured_joint_states: ''
    # |measured - reference| above this stops the car (the shortest stop), aborts the goal and
    # sets CarState.fault (m). 20 mm suits a trajectory-following drive (feed-forward + PD
    # tracks a journey to well under 1 mm). A velocity drive lags by about its speed loop's
    # time constant times the speed plus one command period (50 ms + 10 ms at 2.5 m/s: 0.15 m):
    # give it 0.2 or more.
    max_tracking_error: 0.02
    levelling_tolerance: 0.01   # a goal succeeds once the car is this close to the floor (m; lift standards: about +-10 mm)
    levelling_timeout: 1.0      # the car has this long after the reference arrived to level, else the goal is aborted (s)
    measurement_timeout: 0.5    # no measurement for longer than this is a fault (s, node clock)
    door_lock_tolerance: 0.005  # with door_width > 0: the car starts only with every measured door panel this close to closed (m)
    # Before it serves, the node looks this long (wall s) for another node of its full name, and
    # as an RMF lift 1 s more for another lift of its rmf_lift_name, and refuses to start if
    # it finds one (docs/node.md); 0 skips the look.
    discovery_wait: 3.5
