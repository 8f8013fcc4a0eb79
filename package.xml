<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lift_kinematics</name>
  <version>0.1.0</version>
  <description>
    Peters' "Ideal Lift Kinematics": closed-form, jerk-limited, time-optimal lift motion
    (a numpy library, a command line tool and an rclpy node that plans and streams journeys).
  </description>
  <maintainer email="lift-kinematics@users.noreply.github.com">lift_kinematics maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- plan_journey's quick path is a small C extension (lift_kinematics/plan/_quick_plan.c). -->
  <build_depend>python3-dev</build_depend>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>lift_kinematics_interfaces</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- The pure-Python `rosbags` package (bag recording/checking) and MuJoCo (`mujoco-core`,
       lift_sim_node's physics) have no rosdep key: they come from PyPI, pinned in
       requirements.txt. -->

  <!-- test/test_lint.py runs flake8 and pydocstyle directly, with ament's settings. -->
  <test_depend>python3-flake8</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-pydocstyle</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- `ruckig` (independent cross-check of the profiles) and `colcon` (build test) come from
       PyPI, pinned in requirements-dev.txt / constraints.txt. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
