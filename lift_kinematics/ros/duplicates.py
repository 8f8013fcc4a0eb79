"""A node refuses to start beside another of its full name, an RMF lift beside one of its name.

Two nodes of one name both serve: ``~/car_state`` alternates between two cars and a client
reaches either; two RMF lifts of one ``rmf_lift_name`` are one lift to a building's fleets.
So before a node serves (:func:`lift_kinematics.ros.run.run_node` asks :func:`duplicate`
once it is created, its interfaces there but not spun, and refuses to start) it looks for
``discovery_wait`` seconds of wall time (a parameter of both nodes):

- on the ROS graph, for another node of its full name (its own participant lists it once);
- as an RMF lift (``rmf_lift_name`` set), also on ``/lift_states`` (as remapped), for a
  LiftState of its lift name, one ``LIFT_STATE_PERIOD_S`` longer: a lift says its state at
  least that often.

Discovery is what bounds it: Fast DDS finds a running participant at once or at its next
announcement, every 3 s (measured on this 2-core machine under load 8: 0 s in half the
cases, up to 3.0 s), hence the default of 3.5 s. It cannot see what discovery does not
show within the wait: a node on another ``ROS_DOMAIN_ID``, behind ``ROS_AUTOMATIC_DISCOVERY_RANGE``
(another host with LOCALHOST), a partition or a discovery server the two do not share, or
one discovered later than the wait (a loaded or slow network); an RMF lift whose clock does
not run (sim time, paused) says no state. Two started within the wait of each other both
refuse. A node killed without saying goodbye (SIGKILL) stays in the graph until its lease
ends (Fast DDS: 20 s): a node of its name started meanwhile refuses too.
"""

import time

from lift_kinematics.ros.qos import LIFT_STATE_QOS
from lift_kinematics.ros.rmf_msgs import import_rmf_lift_msgs
import rclpy
from rclpy.executors import SingleThreadedExecutor

WAIT_PARAMETER = 'discovery_wait'
LIFT_NAME_PARAMETER = 'rmf_lift_name'
LIFT_STATES = '/lift_states'
LIFT_STATE_PERIOD_S = 1.0  # an RMF lift says its state at least this often (s)
_POLL_S = 0.05  # s between two looks at the graph


def duplicate(node, running):
    """Look for a duplicate of ``node`` while ``running()``; return what was seen, or ''.

    The look lasts the node's ``discovery_wait`` (s; 0 or no such parameter: none), and
    ``LIFT_STATE_PERIOD_S`` more for an RMF lift; it ends at once on a duplicate.

    :return: one line saying what was seen and what to do, or '' (none, or stopped)
    """
    wait_s = _parameter(node, WAIT_PARAMETER, 0.0)
    if wait_s <= 0.0:
        return ''
    lift_name = _parameter(node, LIFT_NAME_PARAMETER, '')
    watch = _LiftStates(node, lift_name) if lift_name else None
    started = time.monotonic()
    try:
        while running():
            waited = time.monotonic() - started
            if waited < wait_s and _others_of_its_name(node):
                return _same_name(node, waited)
            if watch is not None and watch.seen:
                return (f'another RMF lift named {lift_name!r} publishes {watch.topic} (seen '
                        f'after {waited:.1f} s): this one does not start; a lift name is one '
                        'lift of the building: give each lift its own rmf_lift_name')
            if waited >= wait_s + (LIFT_STATE_PERIOD_S if watch is not None else 0.0):
                return ''
            if watch is None:
                time.sleep(_POLL_S)
            else:
                watch.spin(_POLL_S)
    finally:
        if watch is not None:
            watch.destroy()
    return ''


def _parameter(node, name, default):
    """Return the value of ``node``'s parameter ``name``, or ``default`` if it has none."""
    return node.get_parameter(name).value if node.has_parameter(name) else default


def _others_of_its_name(node):
    """Return whether the graph holds another node of ``node``'s name and namespace."""
    own = (node.get_name(), node.get_namespace())
    return node.get_node_names_and_namespaces().count(own) > 1


def _same_name(node, waited_s):
    """Return the refusal of a node whose full name another node has (seen after waited_s)."""
    name = node.get_name()
    return (f'another node {node.get_fully_qualified_name()} is running (seen after '
            f'{waited_s:.1f} s): this one does not start; to run a second lift beside it, '
            f'give this one a name of its own (-r __node:={name}_2) or a namespace '
            '(-r __ns:=/bank_b)')


class _LiftStates:
    """The LiftStates of one lift name on the node's ``/lift_states``, on a hidden node."""

    def __init__(self, node, lift_name):
        """Subscribe, on a hidden node of ``node``'s context, to LiftStates of ``lift_name``.

        The hidden node takes no ROS arguments (a ``-r __node:=`` would give it the node's
        name); the topic is the node's ``/lift_states`` as remapped.
        """
        _, state_type = import_rmf_lift_msgs()
        self.topic = node.resolve_topic_name(LIFT_STATES)
        self.seen = False
        self._node = rclpy.create_node(
            f'_{node.get_name()}_lift_check', context=node.context, use_global_arguments=False,
            start_parameter_services=False, enable_rosout=False)
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(self._node)
        self._node.create_subscription(state_type, self.topic, self._on_state, LIFT_STATE_QOS)
        self._lift_name = lift_name

    def _on_state(self, message):
        """Note a LiftState of the lift name."""
        self.seen = self.seen or message.lift_name == self._lift_name

    def spin(self, timeout_s):
        """Take what came, waiting up to ``timeout_s`` (s)."""
        self._executor.spin_once(timeout_sec=timeout_s)

    def destroy(self):
        """Destroy the executor and the hidden node."""
        self._executor.shutdown()
        self._node.destroy_node()
