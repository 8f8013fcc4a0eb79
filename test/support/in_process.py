"""The real lift node run in the test's own process, its executors in threads.

As ``main`` runs them: the services and the action in a MultiThreadedExecutor of three
threads, the stream in its :class:`~lift_kinematics.ros.stream.StreamThread`. A test reaches
into the node (its controller, its action server) to inject a failure or a delay, and talks
to it over DDS as to any node (test_node_guards.py, test_node_goal_window.py).
"""

from contextlib import contextmanager
import threading


class Logger:
    """Records the node's log lines by level; passes nothing on."""

    def __init__(self):
        self.lines = []

    def __getattr__(self, level):
        return lambda text, **kwargs: self.lines.append((level, text))

    def errors(self):
        return [text for level, text in self.lines if level == 'error']


class InProcess:
    """A node of this process: its topic names, the node itself, its log."""

    def __init__(self, node, namespace):
        self.node = node
        self.namespace = namespace
        self.log = Logger()

    def topic(self, name):
        return f'{self.namespace}/lift_kinematics/{name}'


@contextmanager
def lift_in_process(context, namespace, parameter_overrides=()):
    """Run a LiftKinematicsNode on the default config (floors B1 .. 10) in this process.

    Yield its :class:`InProcess` (its log lines recorded, not printed); stop it after.

    :param parameter_overrides: rclpy Parameters given at start-up (``-p`` of a process)
    """
    from lift_kinematics.ros.node import LiftKinematicsNode
    from lift_kinematics.ros.stream import StreamThread
    from rclpy.executors import MultiThreadedExecutor
    node = LiftKinematicsNode(context=context, namespace=namespace,
                              parameter_overrides=list(parameter_overrides))
    lift = InProcess(node, namespace)
    logger = node.get_logger()  # the node's one logger, which its publisher logs on too
    for level in ('debug', 'info', 'warning', 'error', 'fatal'):
        setattr(logger, level, getattr(lift.log, level))
    executor = MultiThreadedExecutor(num_threads=3, context=context)
    executor.add_node(node)
    stream = StreamThread(node)
    stopping = threading.Event()

    def spin():
        while not stopping.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield lift
    finally:
        stopping.set()
        thread.join()
        stream.stop()
        node.destroy_node()
        executor.shutdown()
