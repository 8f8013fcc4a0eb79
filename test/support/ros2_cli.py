"""The docs' ``ros2`` command lines without ros2cli (not on PyPI): what each does, by a probe.

Each verb the docs use does here what ros2cli does with the same arguments:

- ``ros2 service call NAME TYPE [YAML]``: one call; returns the response;
- ``ros2 action send_goal NAME TYPE YAML [--feedback]``: one goal; returns its result;
- ``ros2 topic pub --once [-w N] TOPIC TYPE YAML``: one message, once N subscriptions match;
- ``ros2 topic echo [--qos-durability D] [--qos-reliability R] TOPIC``: until one message;
- ``ros2 param set NODE NAME VALUE``: the value typed by YAML, as ros2param types it.

The YAML fills the message as ros2cli's ``set_message_fields`` does (nested mappings, lists;
an integer for a float field is that float). Any other command (``ros2 run`` and ``ros2
launch`` start nodes: see test_readme; ``ros2 bag``, ``ros2 control``, other packages')
raises :class:`NotHere`.
"""

import importlib
import shlex

from support.nodes import CALL_TIMEOUT_S
import yaml


class NotHere(Exception):
    """A ``ros2`` command this stand-in does not run (the text says which)."""


def message_type(name):
    """Return the class of ``pkg/msg/Type`` (srv, action)."""
    package, kind, type_name = name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), type_name)


def fill(message, values):
    """Set the fields of ``message`` from ``values`` (a mapping, nested for nested messages)."""
    for key, value in (values or {}).items():
        current = getattr(message, key)
        if isinstance(value, dict):
            fill(current, value)
        else:
            setattr(message, key, float(value) if isinstance(current, float) else value)
    return message


def run(probe, command):
    """Run one ``ros2`` command line by ``probe``; return what it prints, as a message.

    :raises NotHere: for a command this stand-in does not run
    """
    words = shlex.split(command)
    verb = tuple(words[1:3])
    if verb == ('service', 'call'):
        name, type_name, *rest = words[3:]
        srv = message_type(type_name)
        client = probe.client(srv, name)
        try:
            return probe.call(client, fill(srv.Request(), yaml.safe_load(rest[0]) if rest
                                           else None))
        finally:
            probe.node.destroy_client(client)
    if verb == ('action', 'send_goal'):
        name, type_name, goal = [word for word in words[3:] if not word.startswith('--')]
        return _send_goal(probe, name, message_type(type_name), yaml.safe_load(goal))
    if verb == ('topic', 'pub'):
        return _publish(probe, words[3:])
    if verb == ('topic', 'echo'):
        return _echo(probe, words[3:])
    if verb == ('param', 'set'):
        node, name, value = words[3:]
        (result,) = probe.set_parameters(node, **{name: yaml.safe_load(value)})
        assert result.successful, result.reason
        return result
    raise NotHere(command)


def _send_goal(probe, name, action_type, goal):
    """Send one goal; return its result (the goal must be accepted)."""
    from rclpy.action import ActionClient
    client = ActionClient(probe.node, action_type, name)
    try:
        assert client.wait_for_server(timeout_sec=CALL_TIMEOUT_S), f'no action server {name}'
        sent = client.send_goal_async(fill(action_type.Goal(), goal))
        assert probe.spin_until(sent.done, CALL_TIMEOUT_S) and sent.result().accepted
        done = sent.result().get_result_async()
        assert probe.spin_until(done.done, CALL_TIMEOUT_S), f'no result from {name}'
        return done.result().result
    finally:
        client.destroy()


def _options(words, flags):
    """Return ``({flag: value}, positional words)`` of ``words``; ``flags`` take a value."""
    found, positional = {}, []
    items = iter(words)
    for word in items:
        if word in flags:
            found[word] = next(items)
        elif word.startswith('-'):
            found[word] = True
        else:
            positional.append(word)
    return found, positional


def _publish(probe, words):
    """``topic pub --once [-w N] TOPIC TYPE YAML``: publish once N subscriptions match."""
    options, (topic, type_name, values) = _options(words, ('-w', '--wait-matching-subscriptions'))
    assert '--once' in options, 'the docs publish once'
    publisher = probe.node.create_publisher(message_type(type_name), topic, 10)
    try:
        wanted = int(options.get('-w', options.get('--wait-matching-subscriptions', 0)))
        assert probe.spin_until(lambda: publisher.get_subscription_count() >= wanted)
        message = fill(message_type(type_name)(), yaml.safe_load(values))
        publisher.publish(message)
        probe.spin_for(0.5)  # as ros2cli, which waits a moment before it exits
        return message
    finally:
        probe.node.destroy_publisher(publisher)


def _echo(probe, words):
    """``topic echo [--qos-durability D] [--qos-reliability R] TOPIC``: its first message."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    options, (topic,) = _options(words, ('--qos-durability', '--qos-reliability'))
    qos = QoSProfile(depth=10, durability=DurabilityPolicy[
        options.get('--qos-durability', 'volatile').upper()], reliability=ReliabilityPolicy[
        options.get('--qos-reliability', 'reliable').upper()])
    assert probe.spin_until(lambda: topic in dict(probe.node.get_topic_names_and_types())), topic
    types = dict(probe.node.get_topic_names_and_types())
    inbox = probe.subscribe(message_type(types[topic][0]), topic, qos)
    try:
        probe.wait_for_publisher(inbox)
        return inbox.messages[0]
    finally:
        inbox.close()
