"""The node's interfaces as one list, and the SROS2 policy that allows exactly them.

Pure Python (no rclpy): ``lift-kinematics permissions`` writes the policy without ROS. The
list is the node's (``lift_kinematics.ros.node``, ``outputs``, ``stream``) by name;
test/e2e/test_permissions.py starts a node with every feature on and checks that its graph
is this list, so a new topic or service of the node fails that test until it is added here.
The policy is SROS2's policy format (version 0.2.0), for ``ros2 security create_permission``
(docs/security.md).
"""

from dataclasses import dataclass
from xml.sax.saxutils import escape

from lift_kinematics.ros.topics import TOPIC_TYPES

# The node's private topics it publishes: the stream, the announcements, the car's state,
# the standard outputs (each can be switched off; allowed all the same) and RViz's markers.
PUBLISHED = (*TOPIC_TYPES, 'markers')
SERVICES = ('plan_journey', 'estimate', 'stop', 'resume', 'door')
ACTIONS = ('go_to_floor',)
# What rclpy gives every node that starts its parameter services (the lift node does; its
# stream node does not) and the type description service every Jazzy node has.
PARAMETER_SERVICES = ('describe_parameters', 'get_parameter_types', 'get_parameters',
                      'list_parameters', 'set_parameters', 'set_parameters_atomically')
TYPE_DESCRIPTION_SERVICE = 'get_type_description'
# An action's topics and services, under ``<action>/_action/`` (how DDS sees an action).
ACTION_TOPICS = ('feedback', 'status')
ACTION_SERVICES = ('send_goal', 'get_result', 'cancel_goal')
# Open-RMF's absolute topics (docs/rmf.md): requests in, states out; /lift_states is also
# read at start-up while ``discovery_wait`` looks for another lift of the same name.
LIFT_REQUESTS, LIFT_STATES = '/lift_requests', '/lift_states'
ROSOUT, PARAMETER_EVENTS, CLOCK = '/rosout', '/parameter_events', '/clock'


@dataclass(frozen=True)
class NodeInterfaces:
    """One node's allowed names (absolute): topics it publishes and reads, services, actions."""

    node: str  # full name, e.g. /lift_1/lift_kinematics
    publish: tuple
    subscribe: tuple
    reply: tuple
    execute: tuple  # actions it serves

    def expanded(self):
        """Return (publish, subscribe, reply) with each action's own topics and services."""
        topics = tuple(f'{a}/_action/{t}' for a in self.execute for t in ACTION_TOPICS)
        services = tuple(f'{a}/_action/{s}' for a in self.execute for s in ACTION_SERVICES)
        return (tuple(sorted(self.publish + topics)), tuple(sorted(self.subscribe)),
                tuple(sorted(self.reply + services)))


def split_name(node):
    """Return (namespace, name) of a node's full name ``/ns/name`` ('/' for the root)."""
    if not node.startswith('/') or node.endswith('/') or '//' in node:
        raise ValueError(f'node must be a full node name like /lift_1/lift_kinematics, '
                         f'not {node!r}')
    namespace, _, name = node.rpartition('/')
    return namespace or '/', name


def node_interfaces(node, rmf=False, measured='', sim_time=False):
    """Return the :class:`NodeInterfaces` of the lift node and of its hidden stream node.

    :param node: the lift node's full name
    :param rmf: whether it is an Open-RMF lift (``rmf_lift_name`` set)
    :param measured: its ``measured_joint_states`` topic (absolute), '' when open-loop
    :param sim_time: whether it runs on ``use_sim_time`` (the stream node reads /clock)
    """
    namespace, name = split_name(node)
    private = tuple(f'{node}/{topic}' for topic in PUBLISHED)
    lift = NodeInterfaces(
        node=node,
        publish=tuple(sorted(private + (ROSOUT, PARAMETER_EVENTS)
                             + ((LIFT_STATES,) if rmf else ()))),
        subscribe=(LIFT_REQUESTS, LIFT_STATES) if rmf else (),
        reply=tuple(sorted(f'{node}/{s}' for s in (
            *SERVICES, *PARAMETER_SERVICES, TYPE_DESCRIPTION_SERVICE))),
        execute=tuple(f'{node}/{action}' for action in ACTIONS))
    stream = f'{namespace.rstrip("/")}/_{name}_stream'  # lift_kinematics.ros.stream's name
    stream_node = NodeInterfaces(
        node=stream, publish=(PARAMETER_EVENTS,),
        subscribe=tuple(sorted((CLOCK,) * sim_time + (measured,) * bool(measured))),
        reply=(f'{stream}/{TYPE_DESCRIPTION_SERVICE}',), execute=())
    return lift, stream_node


def policy_xml(nodes, enclave):
    """Return the SROS2 policy (XML text) of ``nodes`` (NodeInterfaces) in ``enclave``."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<!-- Written by lift-kinematics permissions: the lift node\'s interfaces, no '
             'more. -->',
             '<policy version="0.2.0">', '  <enclaves>',
             f'    <enclave path="{escape(enclave)}">', '      <profiles>']
    for interfaces in nodes:
        namespace, name = split_name(interfaces.node)
        lines.append(f'        <profile ns="{escape(namespace)}" node="{escape(name)}">')
        for tag, kind, names in (('topics', 'publish', interfaces.publish),
                                 ('topics', 'subscribe', interfaces.subscribe),
                                 ('services', 'reply', interfaces.reply),
                                 ('actions', 'execute', interfaces.execute)):
            if names:
                item = tag[:-1]
                lines.append(f'          <{tag} {kind}="ALLOW">')
                lines += [f'            <{item}>{escape(n)}</{item}>' for n in names]
                lines.append(f'          </{tag}>')
        lines.append('        </profile>')
    lines += ['      </profiles>', '    </enclave>', '  </enclaves>', '</policy>', '']
    return '\n'.join(lines)
