"""Entry point of ``lift_kinematics_node``: SIGINT and SIGTERM wait until the node can take them.

A console script imports its module before it calls anything, and the node's imports (numpy,
rclpy, the message packages) take most of a second. A signal then would interrupt an import
with a KeyboardInterrupt traceback, before :func:`lift_kinematics.ros.node.main` installs its
handler. So :func:`main` first blocks both signals (a blocked signal stays pending, it is not
lost), then imports the node; the node's ``main`` installs its handler and releases them
(:mod:`lift_kinematics.ros.signals`), which delivers a pending signal at once: the node then
stops cleanly (exit 0) before it serves. This module and the package's ``__init__`` import nothing
heavy, so the signals are blocked within milliseconds of our code starting.

Not covered: the interpreter's own start-up before this module runs (its ``site`` import,
and, when started without ``_ROS_WHEELS_BOOTSTRAP_COMPLETE`` in the environment, e.g. from a
shell, the whole first interpreter, which ``ros_wheels_bootstrapper.pth`` replaces with
``os.execve``). A SIGINT there ends the process with Python's own "Fatal Python error:
init_import_site" traceback (exit 1) or kills it (-2): see
``test_early_signal_stops_node_cleanly``.
"""

from lift_kinematics.ros.signals import hold_stop_signals


def main():
    """Run ``lift_kinematics_node`` with the stop signals held until it handles them.

    :return: the node's exit status (see :func:`lift_kinematics.ros.node.main`)
    """
    hold_stop_signals()
    from lift_kinematics.ros.node import main as node_main  # after the block, by design
    return node_main()
