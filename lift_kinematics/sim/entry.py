"""Entry point of ``lift_sim_node``: the stop signals wait until the simulator can take them.

As :mod:`lift_kinematics.ros.entry` for the lift node: SIGINT and SIGTERM are blocked before
the heavy imports (numpy, MuJoCo, rclpy) and released by :func:`lift_kinematics.sim.node.main`
once its handler is installed, so a signal during start-up stops it cleanly (exit 0).
"""

from lift_kinematics.ros.signals import hold_stop_signals


def main():
    """Run ``lift_sim_node`` with the stop signals held until it handles them.

    :return: the simulator's exit status (see :func:`lift_kinematics.sim.node.main`)
    """
    hold_stop_signals()
    from lift_kinematics.sim.node import main as sim_main  # after the block, by design
    return sim_main()
