"""The ROS arguments read again as rcl reads each source, the last winning (ros/arguments.py).

rcl's own reading is the reference: a node in this process (not spun) given one source as its
own arguments (``cli_args``, no global ones), whose overrides rclpy took from rcl. One source
alone is typed right by rcl; what it gets wrong is several sources of one parameter, which
the last tests show.
"""

import math
import re

from support.constants import CONFIG
import pytest

from lift_kinematics.ros import arguments
from lift_kinematics.ros.arguments import ArgumentsRefused

# Values of a ``-p``: rcl's typing rules at their edges (bools, C's strtol and strtod, quotes,
# YAML's specials, lists), and values rcl refuses.
VALUES = [
    ' ', 'fast', "'3'", '"3"', '3', '-0', '+3', '010', '08', '00', '0x1A', '0x', '0b1', '0o17',
    '9223372036854775807', '9223372036854775808', '-9223372036854775809', '1e5', '1E5', '.5',
    '1.', '1e5.0', '1_0', '1,5', 'inf', '-Infinity', 'nan', 'NaN', 'nan(123)', '.inf',
    '-.Inf', '+.INF', '.NaN', '1e999', '-1e999', '1e-400', '1e-310', '2.2250738585072014e-308',
    '0x1p3', '0x1.8', '0x1p-1074', 'y', 'Y', 'n', 'yes', 'on', 'Off', 'TRUE', 'tRUE', '~',
    'null', '#x', '3 # c', '|\n  3', '- 1', '[]', '[1, 2]', '[1, ]', '[[1], [2]]', "['a', 'b']",
    "['1', b]", '[true, false]', '[1.0, 2.5]', '[1, 2.5]', '[a, 1]', '{a: 1}', 'a: b', '[1',
    "'a'b", '[{a: 1}]',
]
# Lists of lists, refused here: rcl reads them as their last inner list.
NESTED = ['[[1], [2]]', '[[1]]']
VALUES += NESTED


def rcl_overrides(rclpy_context, *ros_arguments, name='lift_kinematics', namespace='/'):
    """Return ``{name: (type name, value)}`` rclpy took from rcl for these arguments alone.

    :raises Exception: rcl's error, if it refuses them
    """
    from rclpy.node import Node
    node = Node(name, namespace=namespace, context=rclpy_context,
                cli_args=['--ros-args', *ros_arguments], use_global_arguments=False,
                start_parameter_services=False, enable_rosout=False)
    try:
        return {key: (p.type_.name, p.value) for key, p in node._parameter_overrides.items()}
    finally:
        node.destroy_node()


def ours(argv, fqn='/lift_kinematics'):
    """Return ``{name: (type name, value)}`` that arguments.read gives the node ``fqn``."""
    overrides = arguments.read(['lift_kinematics_node', *argv]).overrides(fqn)
    return {key: (o.parameter.type_.name, o.parameter.value) for key, o in overrides.items()}


def comparable(overrides):
    """Return ``overrides`` with NaN spelt so that two of them compare equal."""
    return {key: (kind, 'nan' if isinstance(value, float) and math.isnan(value) else value)
            for key, (kind, value) in overrides.items()}


@pytest.mark.parametrize('text', VALUES)
def test_a_value_is_typed_as_rcl_types_it(rclpy_context, text):
    """Type and value as rcl's, or refused where rcl refuses it (and a list of lists)."""
    try:
        theirs = rcl_overrides(rclpy_context, '-p', f'x:={text}')
    except Exception:  # noqa: B902 - rcl's error type is private
        refused_by_rcl = True
    else:
        refused_by_rcl = text in NESTED  # which rcl reads as the last inner list
    if refused_by_rcl:
        with pytest.raises(ArgumentsRefused) as refused:
            ours(['--ros-args', '-p', f'x:={text}'])
        assert refused.value.name == 'x' and f'-p x:={text}' in str(refused.value)
        return
    got = ours(['--ros-args', '-p', f'x:={text}'])
    if theirs.get('x', ('NOT_SET', None))[0] == 'NOT_SET':  # rclpy drops a NOT_SET one
        assert got == {'x': ('NOT_SET', None)}
    else:
        assert comparable(got) == comparable(theirs)


FILE = """\
/**:
  ros__parameters:
    a: 1
    nested:
      b: x
      c: [1.0, 2.0]
    empty: []
/ns:
  car:
    ros__parameters:
      d: yes
car:
  ros__parameters:
    e: '3'
/*/car:
  ros__parameters:
    f: 0x10
"""


@pytest.mark.parametrize('name, namespace', [('car', '/ns'), ('car', '/'), ('lift', '/a/b')])
def test_a_params_file_is_read_as_rcl_reads_it(rclpy_context, tmp_path, name, namespace):
    """Nested names, the node-name patterns (/**, /ns car, car, /*/car) matched per node."""
    path = tmp_path / 'params.yaml'
    path.write_text(FILE)
    theirs = rcl_overrides(rclpy_context, '--params-file', str(path), name=name,
                           namespace=namespace)
    fqn = f'{namespace.rstrip("/")}/{name}'
    got = ours(['--ros-args', '--params-file', str(path)], fqn)
    assert got == theirs
    assert arguments.read(['x', '--ros-args', '--params-file', str(path)]).overrides(
        fqn)['a'].source == str(path)


@pytest.mark.parametrize('text, says', [
    ('/**:\n  ros__parameters:\n    a:\n', 'a: no value (line 3)'),
    ('/**:\n  ros__parameters:\n    h: [0, 3.5]\n', 'h: every value of a list must have one '
     'type, not double and integer (line 3)'),
    ('- 1\n', 'not a mapping of node names'),
    ('/**: [\n', 'not YAML'),
])
def test_a_file_rcl_cannot_read_is_refused_naming_what(rclpy_context, tmp_path, text, says):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(Exception):  # noqa: B017 - rcl's error type is private
        rcl_overrides(rclpy_context, '--params-file', str(path))
    with pytest.raises(ArgumentsRefused) as refused:
        ours(['--ros-args', '--params-file', str(path)])
    assert str(refused.value).startswith(f'--params-file {path}: ') and says in str(refused.value)


def test_a_missing_file_is_refused():
    with pytest.raises(ArgumentsRefused, match='--params-file /no/such.yaml: No such file'):
        ours(['--ros-args', '--params-file', '/no/such.yaml'])


def test_a_p_after_the_file_wins_whatever_its_type(rclpy_context):
    """tools/run_node.sh's command line: rcl keeps the file's 2.5, the command line says 'fast'."""
    argv = ['--params-file', str(CONFIG), '-p', 'max_velocity:=fast']
    assert rcl_overrides(rclpy_context, *argv)['max_velocity'] == ('DOUBLE', 2.5)  # the cause
    overrides = arguments.read(['x', '--ros-args', *argv]).overrides('/lift_kinematics')
    assert overrides['max_velocity'].parameter.value == 'fast'
    assert overrides['max_velocity'].source == '-p max_velocity:=fast'
    assert overrides['max_jerk'].source == str(CONFIG)


def test_the_last_source_wins_over_a_node_block_and_an_empty_list_replaces(rclpy_context,
                                                                           tmp_path):
    """A later -p beats a file's /lift_kinematics block, a -p of [] a list (rcl: neither)."""
    path = tmp_path / 'node.yaml'
    path.write_text('/**:\n  ros__parameters:\n    max_jerk: 2.0\n'
                    '/lift_kinematics:\n  ros__parameters:\n    max_jerk: 3.0\n'
                    "    floor_names: ['a']\n")
    argv = ['--params-file', str(path), '-p', 'max_jerk:=1.0', '-p', 'floor_names:=[]']
    theirs = rcl_overrides(rclpy_context, *argv)
    assert theirs['max_jerk'] == ('DOUBLE', 3.0) and theirs['floor_names'] == (
        'STRING_ARRAY', ['a'])  # the cause
    assert ours(['--ros-args', *argv]) == {'max_jerk': ('DOUBLE', 1.0),
                                           'floor_names': ('NOT_SET', None)}


def test_a_p_for_a_named_node_and_every_section_of_ros_arguments():
    """``node:name:=value`` only for that node; -p outside --ros-args (after --) is no rule."""
    argv = ['--ros-args', '-p', 'car:a:=1', '-p', 'other:a:=2', '-r', '__node:=car', '--',
            '-p', 'a:=3', '--ros-args', '--param', 'b:=4']
    assert ours(argv, '/car') == {'a': ('INTEGER', 1), 'b': ('INTEGER', 4)}
    assert ours(argv, '/ns/car') == {'b': ('INTEGER', 4)}


def test_init_keeps_what_it_read_for_its_context(tmp_path):
    import rclpy
    context = rclpy.Context()
    arguments.init(['x', '--ros-args', '-p', 'a:=1'], context=context)
    try:
        line = arguments.command_line(context)
        assert line.overrides('/n')['a'].parameter.value == 1
        assert arguments.command_line(rclpy.Context()) is None
    finally:
        context.try_shutdown()
    with pytest.raises(ArgumentsRefused):  # before rclpy: that context stays uninitialised
        arguments.init(['x', '--ros-args', '-p', 'a:=[1, 2.5]'], context=rclpy.Context())


@pytest.mark.parametrize('rule, says', [
    ('max_velocity:=1.6', 'max_velocity:=1.6 needs a flag before it: a parameter is -p '
     'max_velocity:=1.6'),
    ('__node:=car_2', '__node:=car_2 needs a flag before it: a remap is -r __node:=car_2'),
    ('/a:=/b', '/a:=/b needs a flag before it: a remap is -r /a:=/b'),
])
def test_a_rule_without_its_flag_is_refused_saying_which(rule, says):
    """tools/run_node.sh max_velocity:=1.6 (the -p forgotten): rcl would say 'unknown'."""
    with pytest.raises(ArgumentsRefused, match=f'^{re.escape(says)}$'):
        ours(['--ros-args', '--params-file', str(CONFIG), rule])
    assert ours(['--ros-args', '-r', rule, '--', rule]) == {}  # a flag's value; outside


def test_the_arguments_outside_the_ros_arguments():
    argv = ['lift_kinematics_node', '--help', '--ros-args', '-p', 'a:=1', '--', 'x']
    assert arguments.plain_arguments(argv) == ['--help', 'x']
    assert arguments.plain_arguments(['--ros-args', '-p', 'a:=1']) == []
