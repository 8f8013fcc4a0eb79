<?xml version="1.0"?>
<!--
  A lift car on a prismatic joint, for ros2_control, RViz and Gazebo (plain URDF, no xacro).

  lift_shaft      the shaft, fixed to the world: the node's frame_id (config/lift_kinematics.yaml)
  lift_car        the car; its origin is the car floor, at the joint position above the shaft origin
  lift_car_joint  prismatic along +z (up, REP 103), the node's joint_name

  <limit>: velocity = the node's rated max_velocity (2.5 m/s) and the travel -4 .. 36 m, the
  lowest to the highest of floor_heights (B1 to 10 in config/lift_kinematics.yaml).
  test/test_sim_files.py keeps both equal to the config. URDF has no
  acceleration or jerk limit: the ratings a and j are the node's max_acceleration and
  max_jerk in config/lift_kinematics.yaml, which bound every motion the node plans (the
  trajectories it sends already respect them). effort is required by URDF and not used here:
  set your drive's rated force (N).

  The door (issue 26): a center door of two panels on the car's front face (y = -0.7 m, the
  face ~/markers draws it on), each a link on a prismatic joint along that face whose position
  is the panel's travel from closed (the node's door joints, docs/car.md "The power door"):
  lift_car_door_left opens towards -x, lift_car_door_right towards +x. <limit>: travel 0 ..
  0.4 m, a 0.8 m clear opening (door_width 0.8, the docs' example; the node's default 0 is the
  timed door, which has no panels to move), velocity = door_max_velocity's default (0.3 m/s).
  Each panel is 20 kg, taken from the car body (960 kg), so the car's whole mass stays 1000 kg
  (docs/ros2_control.md). A side door is one panel on joint lift_car_door travelling the whole
  width: replace the two by it.

  The ros2_control block uses mock_components/GenericSystem (no simulator: commands become
  states, velocity commands integrated); docs/ros2_control.md shows the Gazebo (gz_ros2_control) variant.
-->
<robot name="lift_car">
  <material name="shaft_grey">
    <color rgba="0.6 0.6 0.6 0.2"/>
  </material>
  <material name="car_blue">
    <color rgba="0.2 0.4 0.8 1.0"/>
  </material>
  <material name="door_grey">
    <color rgba="0.3 0.3 0.35 1.0"/>
  </material>

  <link name="world"/>
  <joint name="world_to_lift_shaft" type="fixed">
    <parent link="world"/>
    <child link="lift_shaft"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="lift_shaft">
    <visual>
      <origin xyz="0 0 17.25" rpy="0 0 0"/>
      <geometry>
        <box size="2.0 1.8 34.5"/>
      </geometry>
      <material name="shaft_grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1000.0"/>
      <inertia ixx="1000.0" ixy="0.0" ixz="0.0" iyy="1000.0" iyz="0.0" izz="1000.0"/>
    </inertial>
  </link>

  <link name="lift_car">
    <visual>
      <origin xyz="0 0 1.15" rpy="0 0 0"/>
      <geometry>
        <box size="1.6 1.4 2.3"/>
      </geometry>
      <material name="car_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 1.15" rpy="0 0 0"/>
      <geometry>
        <box size="1.6 1.4 2.3"/>
      </geometry>
    </collision>
    <!-- A 1000 kg car: the body 960 kg (a solid box of 1.6 x 1.4 x 2.3 m:
         I = m (b^2 + c^2) / 12) and its two 20 kg door panels. -->
    <inertial>
      <origin xyz="0 0 1.15" rpy="0 0 0"/>
      <mass value="960.0"/>
      <inertia ixx="580.0" ixy="0.0" ixz="0.0" iyy="628.0" iyz="0.0" izz="361.6"/>
    </inertial>
  </link>

  <joint name="lift_car_joint" type="prismatic">
    <parent link="lift_shaft"/>
    <child link="lift_car"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.0" upper="36.0" velocity="2.5" effort="20000.0"/>
  </joint>


  <!-- The left door panel: 0.4 x 0.05 x 2.1 m, 20 kg, closed at x = -0.2 (its origin the
       bottom of its centre). -->
  <link name="lift_car_door_left_panel">
    <visual>
      <origin xyz="0 0 1.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.05 2.1"/>
      </geometry>
      <material name="door_grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 1.05" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="7.354" ixy="0.0" ixz="0.0" iyy="7.617" iyz="0.0" izz="0.2708"/>
    </inertial>
  </link>

  <joint name="lift_car_door_left" type="prismatic">
    <parent link="lift_car"/>
    <child link="lift_car_door_left_panel"/>
    <origin xyz="-0.2 -0.7 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="0.4" velocity="0.3" effort="200.0"/>
  </joint>

  <!-- The right door panel: 0.4 x 0.05 x 2.1 m, 20 kg, closed at x = 0.2 (its origin the
       bottom of its centre). -->
  <link name="lift_car_door_right_panel">
    <visual>
      <origin xyz="0 0 1.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.05 2.1"/>
      </geometry>
      <material name="door_grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 1.05" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="7.354" ixy="0.0" ixz="0.0" iyy="7.617" iyz="0.0" izz="0.2708"/>
    </inertial>
  </link>

  <joint name="lift_car_door_right" type="prismatic">
    <parent link="lift_car"/>
    <child link="lift_car_door_right_panel"/>
    <origin xyz="0.2 -0.7 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.4" velocity="0.3" effort="200.0"/>
  </joint>

  <ros2_control name="LiftCarSystem" type="system">
    <hardware>
      <plugin>mock_components/GenericSystem</plugin>
      <!-- Integrate velocity commands into position (and differentiate position commands). -->
      <param name="calculate_dynamics">true</param>
    </hardware>
    <joint name="lift_car_joint">
      <command_interface name="position">
        <param name="min">-4.0</param>
        <param name="max">36.0</param>
      </command_interface>
      <command_interface name="velocity">
        <param name="min">-2.5</param>
        <param name="max">2.5</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
      <state_interface name="acceleration"/>
    </joint>
  </ros2_control>
</robot>
