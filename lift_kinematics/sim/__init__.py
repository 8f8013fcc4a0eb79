"""The MuJoCo car of ``urdf/lift_car.urdf`` (ROS-free) and the ``lift_sim_node`` around it."""
