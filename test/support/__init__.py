"""Helpers the test files share; no test file imports another.

- :mod:`support.constants`: ``NS``, the repository's paths, the shipped config's values, the
  buildings of the in-process tests;
- :mod:`support.nodes`: the session's ROS domain, ``lift_kinematics_node`` as a subprocess,
  the test process's rclpy probe;
- the rest, one concern each: a car's action client (``car_client``), a hand-driven sim clock
  (``sim_clock``), the simulator as a subprocess (``sim_process``), the load and fault client
  processes (``load_clients``), joint_trajectory_controller's quintic (``jtc_quintic``), a
  launch file's nodes without the launch packages (``launch_description``), the docs' pages
  and their commands (``doc_pages``), the docs' ros2 commands without ros2cli
  (``ros2_cli``), two network-fault scenarios the tests assert and the benchmark prints
  (``net_scenarios``), and the helpers of the in-process controller tests, of the motion
  tests and of the node tests.
"""
