"""``lift-kinematics permissions`` names every topic, service and action the node has.

A node with every feature on (an Open-RMF lift, a measured car, sim time: each adds
interfaces) is started; its graph (the lift node's and its hidden stream node's publishers,
subscriptions and services, as DDS discovery shows them) must be the policy's profiles
exactly, an action counted as its own topics and services. The one name the policy allows
that the graph lacks is /lift_states read by the start-up look for another lift of the name,
which ``discovery_wait: 0`` skips.
"""

import xml.etree.ElementTree as ElementTree

from lift_kinematics.cli import main
from lift_kinematics.ros.permissions import ACTION_SERVICES, ACTION_TOPICS, LIFT_STATES
from rclpy.node import NodeNameNonExistentError

NAMESPACE = '/lift_9'
MEASURED = f'{NAMESPACE}/joint_states'
GRAPH_WAIT_S = 20.0


def policy_profiles(path):
    """Return {(ns, node): {kind: set of names}} of the policy file at ``path``."""
    profiles = {}
    for profile in ElementTree.parse(path).getroot().iter('profile'):
        kinds = {}
        for group in profile:
            (kind, allowed), = group.attrib.items()
            assert allowed == 'ALLOW'
            kinds[kind] = {item.text for item in group}
        profiles[(profile.get('ns'), profile.get('node'))] = kinds
    return profiles


def graph(probe, namespace, name, expected):
    """Return the node's {publish, subscribe, reply} once discovery shows ``expected``.

    Or what it shows after GRAPH_WAIT_S: the graph fills as discovery goes, and a name the
    node drops at start-up (its own /clock subscription, handed to the stream node) may be
    shown a while after.
    """
    node = probe.node

    def names():
        try:
            return names_now()
        except NodeNameNonExistentError:  # not discovered yet
            return None

    def names_now():
        return {
            'publish': {t for t, _ in node.get_publisher_names_and_types_by_node(name, namespace)},
            'subscribe': {t for t, _ in node.get_subscriber_names_and_types_by_node(
                name, namespace)},
            'reply': {t for t, _ in node.get_service_names_and_types_by_node(name, namespace)}}
    probe.spin_until(lambda: names() == expected, GRAPH_WAIT_S)
    return names_now()


def expanded(kinds):
    """Return the policy's kinds with each action as its own topics and services."""
    actions = kinds.pop('execute', set())
    kinds['publish'] = kinds.get('publish', set()) | {
        f'{a}/_action/{t}' for a in actions for t in ACTION_TOPICS}
    kinds['reply'] = kinds.get('reply', set()) | {
        f'{a}/_action/{s}' for a in actions for s in ACTION_SERVICES}
    kinds.setdefault('subscribe', set())
    return kinds


def test_policy_names_every_interface_of_the_node(start_lift_node, ros_probe, tmp_path):
    start_lift_node('lift_kinematics', NAMESPACE, {
        'rmf_lift_name': 'lift_9', 'measured_joint_states': MEASURED, 'use_sim_time': True})
    policy = tmp_path / 'policy.xml'
    assert main(['permissions', '--node', f'{NAMESPACE}/lift_kinematics', '--rmf',
                 '--measured', MEASURED, '--sim-time', '-o', str(policy)]) == 0
    profiles = policy_profiles(policy)
    assert set(profiles) == {(NAMESPACE, 'lift_kinematics'),
                             (NAMESPACE, '_lift_kinematics_stream')}
    assert ElementTree.parse(policy).getroot().find('enclaves/enclave').get('path') == NAMESPACE
    for (namespace, name), kinds in profiles.items():
        allowed = expanded(kinds)
        if name == 'lift_kinematics':
            allowed['subscribe'] = allowed['subscribe'] - {LIFT_STATES}
        seen = graph(ros_probe, namespace, name, allowed)
        assert seen == allowed, (name, seen, allowed)


def test_policy_of_an_open_loop_node_on_wall_time(capsys):
    """No RMF, no measured car, no sim time: no /lift_*, no /clock, no joint states read."""
    assert main(['permissions', '--node', '/lift_kinematics']) == 0
    text = capsys.readouterr().out
    root = ElementTree.fromstring(text.split('\n', 1)[1])
    assert root.find('enclaves/enclave').get('path') == '/'
    subscribed = {t.text for g in root.iter('topics') if g.get('subscribe') for t in g}
    assert subscribed == set()
    assert '/lift_requests' not in text and '/clock' not in text
