"""SIGINT and SIGTERM for ``lift_kinematics_node``: held during start-up, then only recorded.

Imports nothing heavy (the entry point blocks the signals with it before numpy and rclpy
load: :mod:`lift_kinematics.ros.entry`).
"""

import signal

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def hold_stop_signals():
    """Block SIGINT and SIGTERM: one that arrives stays pending until released."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)


def release_stop_signals():
    """Unblock SIGINT and SIGTERM; a pending one is handled before this returns."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def ignore_stop_signals():
    """Ignore SIGINT and SIGTERM from now on (the process ends).

    Python's finalization puts SIG_DFL back in place of a Python handler, though not of
    SIG_IGN; blocking would not do, as a signal goes to any thread that does not block it.
    """
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)


def record_stop_signals():
    """Return a list to which SIGINT and SIGTERM append their numbers; the handler does no more.

    The main loop looks at the list between bounded waits and takes the node down in order,
    before rclpy. (rclpy's own handlers shut the context down at once from another thread
    while a callback may be publishing: "publisher's context is invalid".) The handler
    raises nothing: an exception from it lands wherever the main thread is, in rclpy's
    executor too, and once inside a lock's ``__enter__`` it leaves the lock held for good,
    which a callback thread then waits on at exit (a node that never exits).
    """
    received = []

    def handler(signum, frame):
        received.append(signum)

    for signum in STOP_SIGNALS:
        signal.signal(signum, handler)
    return received


def start_ros(program, name, args=None, hint=lambda error: ''):
    """Record the stop signals, release those held since start-up, then initialise rclpy.

    The start of each executable's ``main`` (``lift_kinematics_node``, ``lift_sim_node``);
    rclpy is imported here, after the signals are handled, not at this module's top. The
    ROS arguments are read first (:func:`lift_kinematics.ros.arguments.init`), each
    parameter's value as rcl reads it.

    :param program: the executable's name, for the error line
    :param name: the node's name, the logger of the FATAL line of a value rcl cannot read
    :param args: the command line (None: ``sys.argv``)
    :param hint: returns extra text for the error (e.g. the type a parameter needs), or ''
    :return: ``(signals, status)``: the list SIGINT and SIGTERM append to, and None once
        rclpy is up, else the exit status: 0 if a stop signal came first, 2 if a parameter's
        value cannot be read (one FATAL line) or rclpy refused the ROS arguments (one line
        on stderr)
    """
    import sys

    from lift_kinematics.ros import arguments
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    received = record_stop_signals()
    release_stop_signals()  # one held since start-up (the entry point) is recorded here
    if received:
        return received, 0
    try:
        arguments.init(args, signal_handler_options=SignalHandlerOptions.NO)
    except arguments.ArgumentsRefused as error:
        rclpy.logging.get_logger(name).fatal(f'{error}{hint(error)}')
        return received, 2
    except Exception as error:  # noqa: B902 - bad --ros-args; rcl's error type is private
        print(f'{program}: cannot start: {error}{hint(error)}', file=sys.stderr)
        return received, 2
    return received, None
