"""The rmf_lift_msgs in the venv are Open-RMF's: same fields, constants and type hashes (RIHS01).

The expected values are those of the team's Open-RMF note (shared/notes/rmf-lift.md, from RMF's
rmf_internal_msgs), written out here independently of ``third_party/rmf_lift_msgs``. The hashes
are checked three ways: as the compiled type support gives them to the middleware (what DDS
discovery carries), as the build installed them (share/rmf_lift_msgs/msg/*.json), and
recomputed here from the note's field table by the RIHS01 rules (sha256 of the compact JSON of
the type description without default values), the rules themselves checked against
builtin_interfaces/Time's shipped hash. Also: a round trip through rclpy's serialization,
``lift_kinematics.ros.rmf_msgs``'s error when the package is missing, tools/setup.sh leaving
the build to another importable rmf_lift_msgs (a full ROS install's), and the package manifest.
"""

import hashlib
import json
import os
import pathlib
import subprocess
import sys
import textwrap
import time

import pytest
from support.constants import NOTE_HASHES, REPO

SHARE = pathlib.Path(sys.prefix) / 'share'
TIME_TYPE = 'builtin_interfaces/msg/Time'

# The note's fields, in order: (name, rosidl Python type string).
NOTE_FIELDS = {
    'LiftState': [
        ('lift_time', 'builtin_interfaces/Time'),
        ('lift_name', 'string'),
        ('available_floors', 'sequence<string>'),
        ('current_floor', 'string'),
        ('destination_floor', 'string'),
        ('door_state', 'uint8'),
        ('motion_state', 'uint8'),
        ('available_modes', 'sequence<uint8>'),
        ('current_mode', 'uint8'),
        ('session_id', 'string'),
    ],
    'LiftRequest': [
        ('lift_name', 'string'),
        ('request_time', 'builtin_interfaces/Time'),
        ('session_id', 'string'),
        ('request_type', 'uint8'),
        ('destination_floor', 'string'),
        ('door_state', 'uint8'),
    ],
}
NOTE_CONSTANTS = {
    'LiftState': {
        'DOOR_CLOSED': 0, 'DOOR_MOVING': 1, 'DOOR_OPEN': 2,
        'MOTION_STOPPED': 0, 'MOTION_UP': 1, 'MOTION_DOWN': 2, 'MOTION_UNKNOWN': 3,
        'MODE_UNKNOWN': 0, 'MODE_HUMAN': 1, 'MODE_AGV': 2, 'MODE_FIRE': 3, 'MODE_OFFLINE': 4,
        'MODE_EMERGENCY': 5,
    },
    'LiftRequest': {
        'REQUEST_END_SESSION': 0, 'REQUEST_AGV_MODE': 1, 'REQUEST_HUMAN_MODE': 2,
        'DOOR_CLOSED': 0, 'DOOR_OPEN': 2,
    },
}
TYPES = sorted(NOTE_HASHES)


def _message_type(name):
    from rmf_lift_msgs import msg

    return getattr(msg, name)


def _field_type_ids():
    """Map the note's type strings to type_description_interfaces' FieldType ids."""
    from type_description_interfaces.msg import FieldType

    return {
        'builtin_interfaces/Time': FieldType.FIELD_TYPE_NESTED_TYPE,
        'string': FieldType.FIELD_TYPE_STRING,
        'sequence<string>': FieldType.FIELD_TYPE_STRING_UNBOUNDED_SEQUENCE,
        'uint8': FieldType.FIELD_TYPE_UINT8,
        'sequence<uint8>': FieldType.FIELD_TYPE_UINT8_UNBOUNDED_SEQUENCE,
        'int32': FieldType.FIELD_TYPE_INT32,
        'uint32': FieldType.FIELD_TYPE_UINT32,
    }


def _description(type_name, fields):
    """Return the hashed part of an individual type description (no default values)."""
    ids = _field_type_ids()
    return {'type_name': type_name, 'fields': [
        {'name': name, 'type': {
            'type_id': ids[kind], 'capacity': 0, 'string_capacity': 0,
            'nested_type_name': TIME_TYPE if kind == 'builtin_interfaces/Time' else ''}}
        for name, kind in fields]}


def _rihs01(type_description, referenced):
    """RIHS01 of a type description: sha256 of its JSON with ', ' and ': ' separators."""
    text = json.dumps({'type_description': type_description,
                       'referenced_type_descriptions': referenced}, separators=(', ', ': '))
    return 'RIHS01_' + hashlib.sha256(text.encode()).hexdigest()


def _without_default_values(description):
    return {**description, 'fields': [
        {key: value for key, value in field.items() if key != 'default_value'}
        for field in description['fields']]}


def _installed_json(package, name):
    return json.loads((SHARE / package / 'msg' / f'{name}.json').read_text())


TIME_DESCRIPTION = _description(TIME_TYPE, [('sec', 'int32'), ('nanosec', 'uint32')])


def test_rihs01_rules_reproduce_builtin_interfaces_time():
    shipped = _installed_json('builtin_interfaces', 'Time')
    assert _rihs01(TIME_DESCRIPTION, []) == shipped['type_hashes'][0]['hash_string']


@pytest.mark.parametrize('name', TYPES)
def test_note_hash_follows_from_note_fields(name):
    description = _description(f'rmf_lift_msgs/msg/{name}', NOTE_FIELDS[name])
    assert _rihs01(description, [TIME_DESCRIPTION]) == NOTE_HASHES[name]


@pytest.mark.parametrize('name', TYPES)
def test_installed_type_description_is_the_notes(name):
    installed = _installed_json('rmf_lift_msgs', name)
    description = installed['type_description_msg']
    assert _without_default_values(description['type_description']) == _description(
        f'rmf_lift_msgs/msg/{name}', NOTE_FIELDS[name])
    assert [_without_default_values(d) for d in description['referenced_type_descriptions']] \
        == [TIME_DESCRIPTION]
    assert {h['type_name']: h['hash_string'] for h in installed['type_hashes']} == {
        f'rmf_lift_msgs/msg/{name}': NOTE_HASHES[name],
        TIME_TYPE: _installed_json('builtin_interfaces', 'Time')['type_hashes'][0][
            'hash_string']}


def test_type_support_hashes_are_the_notes(rclpy_context):
    """The hashes the compiled type support hands the middleware, seen on a publisher.

    (The graph's type name is demangled from the DDS type name, rmf_lift_msgs::msg::dds_::X_.)
    """
    import rclpy

    node = rclpy.create_node('rmf_msgs_hash_probe', context=rclpy_context)
    try:
        topics = {name: f'/rmf_msgs_hash_probe/{name}' for name in TYPES}
        for name in TYPES:
            node.create_publisher(_message_type(name), topics[name], 1)
        deadline = time.monotonic() + 10.0
        hashes = {}
        while len(hashes) < len(TYPES) and time.monotonic() < deadline:
            for name in TYPES:
                for info in node.get_publishers_info_by_topic(topics[name]):
                    hashes[name] = (info.topic_type, str(info.topic_type_hash))
            time.sleep(0.01)
        assert hashes == {name: (f'rmf_lift_msgs/msg/{name}', NOTE_HASHES[name])
                          for name in TYPES}
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name', TYPES)
def test_fields_in_order(name):
    assert list(_message_type(name).get_fields_and_field_types().items()) == NOTE_FIELDS[name]


@pytest.mark.parametrize('name', TYPES)
def test_constants(name):
    message_type = _message_type(name)
    # (A message metaclass's __prepare__ lists the type's constants.)
    assert type(message_type).__prepare__(name, ()) == NOTE_CONSTANTS[name]
    assert {key: getattr(message_type, key) for key in NOTE_CONSTANTS[name]} \
        == NOTE_CONSTANTS[name]


@pytest.mark.parametrize('name, values', [
    ('LiftState', dict(
        lift_name='lift_1', available_floors=['L1', 'L2', 'L3'], current_floor='L2',
        destination_floor='L3', door_state=1, motion_state=1, available_modes=[1, 2],
        current_mode=2, session_id='fleet/robot_1')),
    ('LiftRequest', dict(
        lift_name='lift_1', session_id='fleet/robot_1', request_type=1,
        destination_floor='L3', door_state=2)),
])
def test_serialization_round_trip(name, values):
    from builtin_interfaces.msg import Time
    from rclpy.serialization import deserialize_message, serialize_message

    message_type = _message_type(name)
    stamp_field = next(f for f, kind in NOTE_FIELDS[name] if kind == 'builtin_interfaces/Time')
    message = message_type(**values, **{stamp_field: Time(sec=1_700_000_000, nanosec=999)})
    back = deserialize_message(serialize_message(message), message_type)
    assert back == message and back is not message
    stamp = getattr(back, stamp_field)
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 999)
    for field, value in values.items():
        got = getattr(back, field)  # (a uint8[] comes back as an array.array('B'))
        assert (list(got) if isinstance(value, list) else got) == value, field


def test_import_rmf_lift_msgs_returns_the_types():
    from lift_kinematics.ros.rmf_msgs import import_rmf_lift_msgs

    assert import_rmf_lift_msgs() == (_message_type('LiftRequest'), _message_type('LiftState'))


# Run in a fresh interpreter: a meta-path finder that refuses rmf_lift_msgs, as if absent.
_BLOCKED_IMPORT = textwrap.dedent('''
    import sys


    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if name == 'rmf_lift_msgs' or name.startswith('rmf_lift_msgs.'):
                raise ModuleNotFoundError(f'No module named {name!r}', name=name)


    sys.meta_path.insert(0, Blocker())
    from lift_kinematics.ros.rmf_msgs import import_rmf_lift_msgs
    try:
        import_rmf_lift_msgs()
    except ImportError as error:
        print(type(error).__name__, type(error.__cause__).__name__, error.name)
        print(error)
''')


def test_missing_package_says_how_to_get_it():
    from lift_kinematics.ros.rmf_msgs import MISSING_RMF_LIFT_MSGS

    result = subprocess.run([sys.executable, '-c', _BLOCKED_IMPORT], capture_output=True,
                            text=True, timeout=60, cwd=REPO, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [
        'RmfLiftMsgsMissing ModuleNotFoundError rmf_lift_msgs', MISSING_RMF_LIFT_MSGS]
    assert 'ros-jazzy-rmf-lift-msgs' in MISSING_RMF_LIFT_MSGS
    assert 'tools/setup.sh' in MISSING_RMF_LIFT_MSGS


def test_package_xml():
    from catkin_pkg.package import parse_package

    package = parse_package(REPO / 'third_party' / 'rmf_lift_msgs' / 'package.xml')
    package.validate()
    assert (package.name, package.package_format) == ('rmf_lift_msgs', 3)
    assert 'rosidl_interface_packages' in [group.name for group in package.member_of_groups]


def test_setup_builds_nothing_when_another_rmf_lift_msgs_is_importable(tmp_path):
    """With a ROS install's rmf_lift_msgs on PYTHONPATH, tools/setup.sh uses that one."""
    other = tmp_path / 'rmf_lift_msgs'
    other.mkdir()
    (other / '__init__.py').touch()
    stamp = REPO / '.venv' / '.stamps' / 'rmf_lift_msgs'
    before = stamp.stat().st_mtime_ns
    result = subprocess.run(
        [str(REPO / 'tools' / 'setup.sh')], env={**os.environ, 'PYTHONPATH': str(tmp_path)},
        capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f'setup: rmf_lift_msgs: using {other} (not building third_party/rmf_lift_msgs)' \
        in result.stdout.splitlines(), result.stdout
    assert stamp.stat().st_mtime_ns == before
