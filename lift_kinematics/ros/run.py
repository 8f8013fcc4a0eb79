"""How both executables run their node: :func:`run_node`, and :class:`StartupRefused`.

``lift_kinematics_node`` (:func:`lift_kinematics.ros.node.main`) and ``lift_sim_node``
(:func:`lift_kinematics.sim.node.main`) start, serve and stop the same way; only how they
spin differs, which each gives as ``serve``.
"""

import sys

from lift_kinematics.ros.arguments import plain_arguments
from lift_kinematics.ros.duplicates import duplicate
from lift_kinematics.ros.signals import ignore_stop_signals, start_ros
from lift_kinematics.ros.usage import usage
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException


class StartupRefused(Exception):
    """Parameters a node cannot start with (a bad floor table, a URDF, ...); the text says why."""


def run_node(program, name, create_node, executor, serve, args=None, parameters=None,
             summary='', described_in=''):
    """Run a node until SIGINT or SIGTERM (or until ``serve`` ends); return the exit status.

    With ``-h`` or ``--help`` outside the ROS arguments it prints its usage instead (with the
    parameters: :func:`lift_kinematics.ros.usage.usage`); any other argument there is
    refused (the node takes ROS arguments only).
    The stop signals are recorded and rclpy initialised (:func:`start_ros`); then the
    executor is made, the node created and added to it, and, unless another node of its name
    (or RMF lift of its name) is found within its ``discovery_wait``
    (:func:`lift_kinematics.ros.duplicates.duplicate`), its ``ready_line`` is logged and
    ``serve`` spins. At the end,
    in this order: ``serve`` stops what it started (its threads, their timers), the node is
    destroyed, the executor shut down, then rclpy (``try_shutdown``, whatever happened).
    A node refused its parameters (a ParameterException or :class:`StartupRefused`) or its
    name is said in one FATAL line; rclpy shut down from outside (ExternalShutdownException)
    ends quietly.
    A stop signal never raises (it is only recorded), so SIGINT too ends quietly; one after
    the end is ignored, so the process exits with the status.

    :param program: the executable's name, for an error before rclpy runs
    :param name: the node's name, for the FATAL line's logger
    :param create_node: returns the node (after rclpy.init), with its start-up line
        ``ready_line`` (str)
    :param executor: returns the executor to spin the node in
    :param serve: ``serve(node, executor, running)`` spins while ``running()`` is true
        (no stop signal yet, rclpy up) and returns the exit status (0, or 1 if it failed);
        it stops what it started before it returns or raises
    :param args: ROS arguments for ``rclpy.init``
    :param parameters: the node's table ({name: Spec}): a value that cannot be read is said
        with the type its parameter needs, and ``--help`` lists them
    :param summary: what the node is, one sentence, for ``--help``
    :param described_in: where its parameters are described, for ``--help``
    :return: ``serve``'s status, 0 after a signal or ``--help``, 1 if the node refused its
        parameters or its name, 2 for bad ROS arguments (a value rcl cannot read too) or
        another argument
    """
    table = parameters or {}
    plain = plain_arguments(sys.argv if args is None else args)
    if {'-h', '--help'} & set(plain):
        print(usage(program, summary, name, table, described_in))
        return 0
    if plain:
        print(f'{program}: unknown argument {plain[0]!r}: it takes ROS arguments only, after '
              f'--ros-args ({program} --help)', file=sys.stderr)
        return 2

    def explained(error):
        spec = table.get(getattr(error, 'name', ''))
        return f'; {error.name} must be {spec.needs()}' if spec else ''

    stop_signals, status = start_ros(program, name, args, explained)
    if status is not None:
        return status
    node = None
    spinner = None
    status = 0
    try:
        spinner = executor()
        node = create_node()
        spinner.add_node(node)

        def running():
            return not stop_signals and rclpy.ok()

        refusal = duplicate(node, running)
        if refusal:
            raise StartupRefused(refusal)
        node.get_logger().info(node.ready_line)
        status = serve(node, spinner, running)
    except ExternalShutdownException:
        pass
    except (ParameterException, StartupRefused) as error:
        rclpy.logging.get_logger(name).fatal(str(error))
        status = 1
    finally:
        # The executor first: its last spin can leave its wait generator suspended at a
        # callback it yielded, holding the handles of the node's entities, and destroy_node
        # then waits for them for good (seen: a node hung at exit in destroy_node's
        # destroy_when_not_in_use). shutdown() drops that generator and does not wait for
        # callbacks still running (goals: destroy_node ends them).
        if spinner is not None:
            spinner.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        # Ignored from here to the exit: the interpreter's finalization puts the default
        # handlers back, and a second SIGINT or SIGTERM then (a terminal's Ctrl-C and the one
        # tools/run_sim.sh forwards) killed the process (143) instead of ending it with this
        # status.
        ignore_stop_signals()
    return status
