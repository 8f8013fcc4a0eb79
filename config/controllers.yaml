# ros2_control controllers for the lift car of urdf/lift_car.urdf (joint lift_car_joint).
# Load with the controller_manager (ros2_control_node, or gz_ros2_control's <parameters>).
# Two ways to drive the car from lift_kinematics_node, ONE ACTIVE AT A TIME (both command
# the same joint; see docs/ros2_control.md for switching and remaps):
#   joint_trajectory_controller  <- the node's ~/joint_trajectory (one message per motion)
#   velocity_controller          <- the node's ~/velocity_command (a command every tick)
# The car's acceleration and jerk ratings are the node's (config/lift_kinematics.yaml):
# neither controller limits them, the motions the node sends already respect them.
controller_manager:
  ros__parameters:
    update_rate: 100  # Hz: the node's publish_rate; the trajectory is exact at any rate

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController
    velocity_controller:
      type: velocity_controllers/JointGroupVelocityController

joint_trajectory_controller:
  ros__parameters:
    joints:
      - lift_car_joint
    command_interfaces:
      - position
    state_interfaces:
      - position
      - velocity
    # Points carry position, velocity and acceleration: quintic splines, which reproduce the
    # closed form between the node's knots (lift_kinematics/plan/knots.py).
    interpolation_method: splines
    # The node's trajectories end at rest (the default, stated because it matters here).
    allow_nonzero_velocity_at_trajectory_end: false

velocity_controller:
  ros__parameters:
    joints:
      - lift_car_joint
