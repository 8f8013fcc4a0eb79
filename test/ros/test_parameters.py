"""The parameters' one table and the mechanism both nodes declare, check and apply them by.

The lift node's table (lift_kinematics/car/parameters.py) against what repeats it: the
config YAML (read here as YAML, not through the node), the library's defaults and
docs/node.md's table. Then the mechanism (lift_kinematics/ros/parameters.py) on a node in
this process with a small table of its own, and both real nodes declaring theirs through it,
in this process (not spun).
"""

import importlib.util
import subprocess
import sys

from support.constants import CONFIG as CONFIG_PATH, CONFIG_VALUES as CONFIG, REPO
from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.car.schema import CAR, CAR_MOVES, NODE, OUTPUTS, Spec, STARTUP, STREAM
from lift_kinematics.plan import defaults
import pytest
import yaml

TOOL = REPO / 'tools' / 'parameter_docs.py'


def test_config_yaml_holds_exactly_the_tables_defaults():
    """Every parameter the table marks in_config, with its default and type; nothing else.

    start_position is the one left out (with initial_floor set it may only be given at the
    same height).
    """
    expected = {name: spec.default for name, spec in PARAMETERS.items() if spec.in_config}
    assert CONFIG == expected
    assert {name: type(value) for name, value in CONFIG.items()} == \
        {name: type(value) for name, value in expected.items()}  # 1.0, not 1
    assert [name for name, spec in PARAMETERS.items() if not spec.in_config] == \
        ['start_position']


def test_the_librarys_defaults_are_the_tables_and_the_yamls():
    """plan/defaults.py's constants are the defaults of the parameters of their names."""
    library = {name.lower(): value for name, value in vars(defaults).items() if name.isupper()}
    assert set(library) == {'max_velocity', 'max_acceleration', 'max_jerk', 'sample_period',
                            'door_open_time', 'door_close_time'}
    assert {name: PARAMETERS[name].default for name in library} == library
    assert {name: CONFIG[name] for name in library} == library


def _tool():
    """Import tools/parameter_docs.py (tools/ is no package)."""
    spec = importlib.util.spec_from_file_location('parameter_docs', TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docs_table_is_the_one_written_from_the_table():
    result = subprocess.run([sys.executable, str(TOOL), '--check'], capture_output=True,
                            text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    page = (REPO / 'docs' / 'node.md').read_text()
    rows = page.partition(_tool().BEGIN)[2].partition(_tool().END)[0].splitlines()[3:]
    assert [row.split(' | ')[0].split('`')[1] for row in rows] == list(PARAMETERS)


def test_a_stale_docs_table_is_written_anew_and_a_page_without_markers_refused():
    tool = _tool()
    page = (REPO / 'docs' / 'node.md').read_text()
    stale = page.replace('| `max_velocity` (m/s) | double | 2.5 |',
                         '| `max_velocity` (m/s) | double | 3.0 |')
    assert stale != page and tool.rewritten(stale) == page
    with pytest.raises(ValueError, match='needs the lines'):
        tool.rewritten(page.replace(tool.END, ''))


def test_a_rows_descriptor():
    from lift_kinematics.ros.parameters import descriptor
    rating = descriptor(PARAMETERS['max_velocity'])
    assert rating.description == 'v: the rated speed, which no request may exceed; a change ' \
        'applies to the next motion (m/s)'
    assert rating.additional_constraints == '> 0, ≤ 100' and not rating.read_only
    (interval,) = rating.floating_point_range
    assert (interval.from_value, interval.to_value, interval.step) == (0.0, 100.0, 0.0)
    assert not rating.integer_range
    (count,) = descriptor(PARAMETERS['max_samples']).integer_range
    assert (count.from_value, count.to_value, count.step) == (1, 1000000, 1)
    floors = descriptor(PARAMETERS['floor_names'])
    assert floors.read_only and not floors.floating_point_range and not floors.integer_range
    assert descriptor(PARAMETERS['frame_id']).additional_constraints == \
        'not empty; refused while the car moves'


@pytest.mark.parametrize('row, says', [
    ({'type': 'float', 'default': 1.0}, "type 'float' is not one of"),
    ({'type': 'double', 'default': 1}, 'default 1 is not a double'),
    ({'type': 'int', 'default': True}, 'default True is not a int'),
    ({'type': 'double_array', 'default': [0.0, 3]}, 'is not a double_array'),
    ({'type': 'double', 'default': 1.0, 'low': 0.0}, 'both low and high'),
    ({'type': 'string', 'default': 'a', 'low': 0.0, 'high': 1.0}, 'a range on a string'),
    ({'type': 'double', 'default': 1.0, 'low_open': True}, 'low_open without a range'),
    ({'type': 'double', 'default': 1.0, 'not_empty': True}, 'not_empty on a double'),
    ({'type': 'bool', 'default': True, 'applies': ('the moon',)}, 'not all of'),
    ({'type': 'double', 'default': 1.0, 'refused_while': CAR_MOVES, 'applies': (NODE,)},
     'needs the car'),
])
def test_a_row_that_contradicts_itself_is_refused(row, says):
    with pytest.raises(ValueError, match=says):
        Spec(**{'description': 'x', 'applies': STARTUP, **row})


def test_a_rows_rules_in_words_and_its_refusals():
    positive = Spec(type='double', default=1.0, low=0.0, high=10.0, low_open=True,
                    applies=(CAR,), description='x')
    assert positive.constraints() == '> 0, ≤ 10'
    assert positive.refusal('x', 0.0) == 'x must be > 0, got 0.0'
    assert positive.refusal('x', float('nan')) == 'x must be > 0, got nan'
    assert positive.refusal('x', 10.0) == ''
    free = Spec(type='double', default=0.0, applies=(CAR,), description='x')
    assert free.constraints() == 'finite'
    assert free.refusal('x', float('-inf')) == 'x must be finite, got -inf'
    named = Spec(type='string', default='a', not_empty=True, refused_while=CAR_MOVES,
                 applies=(CAR,), description='x')
    assert named.refusal('x', '') == 'x must not be empty' and named.refusal('x', 'b') == ''
    assert PARAMETERS['door_open_time'].refusal('door_open_time', 3600.001) == \
        'door_open_time must be at most 3600 s, got 3600.001'  # past rclpy's edge tolerance


# ---------------------------------------------------------------- the mechanism, in process
TABLE = {
    'rate': Spec(type='double', default=1.0, unit='Hz', low=0.0, high=10.0, low_open=True,
                 applies=(CAR, STREAM), description='a rate'),
    'heights': Spec(type='double_array', default=[0.0], unit='m', applies=STARTUP,
                    description='some heights'),
    'label': Spec(type='string', default='a', not_empty=True, applies=(NODE,),
                  description='a label'),
    'count': Spec(type='int', default=1, low=1, high=5, applies=(OUTPUTS,),
                  description='a count'),
}


class _Logger:
    def __init__(self):
        self.errors = []

    def error(self, text, **kwargs):
        self.errors.append(text)


@pytest.fixture
def declared(rclpy_context):
    """Yield (node, its NodeParameters of TABLE, the calls of its appliers, its log).

    Overrides as a params file or -p would give them: whole numbers for the doubles.
    """
    import rclpy
    from lift_kinematics.ros.parameters import NodeParameters
    from rclpy.parameter import Parameter
    node = rclpy.create_node(
        'test_parameters_mechanism', context=rclpy_context, start_parameter_services=False,
        enable_rosout=False,
        parameter_overrides=[Parameter('rate', value=3), Parameter('heights', value=[0, 3])])
    log = _Logger()
    node.get_logger = lambda: log
    parameters = NodeParameters(node, TABLE)
    calls = []

    def applier(who, refuse=''):
        def apply(changes):
            calls.append((who, changes))
            return refuse if changes.get('rate') == 4.0 else ''
        return apply

    parameters.apply_with(CAR, applier(CAR, refuse='the car says no'))
    parameters.apply_with(NODE, applier(NODE))
    parameters.apply_with(STREAM, applier(STREAM))
    yield node, parameters, calls, log
    node.destroy_node()


def _set(node, **values):
    from rclpy.parameter import Parameter
    return node.set_parameters_atomically(
        [Parameter(name, value=value) for name, value in values.items()])


def test_whole_numbers_are_doubles_at_start_up_and_on_a_set(declared):
    node, _, calls, _ = declared
    assert node.get_parameter('rate').value == 3.0
    assert node.get_parameter('heights').value == [0.0, 3.0]
    assert _set(node, rate=2).successful
    assert node.get_parameter('rate').value == 2.0
    assert type(node.get_parameter('rate').value) is float
    assert calls == [(CAR, {'rate': 2.0}), (STREAM, {'rate': 2.0})]


def test_a_change_goes_to_who_applies_it_in_order(declared):
    node, _, calls, _ = declared
    assert _set(node, label='b', rate=5.0).successful
    assert calls == [(CAR, {'rate': 5.0}), (NODE, {'label': 'b'}), (STREAM, {'rate': 5.0})]
    del calls[:]
    assert _set(node, count=4).successful  # no applier given for the outputs: stored
    assert node.get_parameter('count').value == 4 and calls == []
    assert _set(node, use_sim_time=True).successful  # rclpy's own: not the table's
    assert calls == []


@pytest.mark.parametrize('values, says', [
    ({'rate': 0.0}, 'rate must be > 0, got 0.0'),
    ({'rate': 11.0}, 'out of range'),  # rclpy's check of the closed range
    ({'label': '', 'rate': 5.0}, 'label must not be empty'),
    ({'heights': [1.0]}, 'read-only'),
    ({'rate': 'fast'}, 'type'),
])
def test_a_refused_value_reaches_nobody(declared, values, says):
    node, _, calls, _ = declared
    before = {name: node.get_parameter(name).value for name in values}
    result = _set(node, **values)
    assert not result.successful and says in result.reason, result.reason
    assert calls == []
    assert {name: node.get_parameter(name).value for name in values} == before


def test_the_car_refusing_stops_the_change_before_the_others(declared):
    node, _, calls, _ = declared
    result = _set(node, rate=4.0, label='b')
    assert (result.successful, result.reason) == (False, 'the car says no')
    assert calls == [(CAR, {'rate': 4.0})]
    assert (node.get_parameter('rate').value, node.get_parameter('label').value) == (3.0, 'a')


def test_a_failing_applier_is_an_internal_error_and_logged(declared):
    node, parameters, _, log = declared

    def boom(changes):
        raise RuntimeError('injected')

    parameters.apply_with(NODE, boom)
    result = _set(node, label='b')
    assert not result.successful
    assert result.reason == "internal error: RuntimeError('injected')"
    (error,) = log.errors
    assert error.startswith('setting parameters failed:\n') and 'RuntimeError: injected' in error
    assert node.get_parameter('label').value == 'a'


# ---------------------------------------------------------------- both nodes
def test_the_lift_node_declares_every_row(rclpy_context):
    """Each parameter as its row says: default, descriptor (range, read-only, description)."""
    from lift_kinematics.ros.node import LiftKinematicsNode
    from lift_kinematics.ros.parameters import descriptor
    node = LiftKinematicsNode(context=rclpy_context, namespace='/test_parameters_lift')
    try:
        assert {name: node.get_parameter(name).value for name in PARAMETERS} == \
            {name: spec.default for name, spec in PARAMETERS.items()}  # 'G' is at 0.0 m
        for name, spec in PARAMETERS.items():
            got, want = node.describe_parameter(name), descriptor(spec)
            assert (got.description, got.additional_constraints, got.read_only,
                    list(got.floating_point_range), list(got.integer_range)) == \
                (want.description, want.additional_constraints, want.read_only,
                 list(want.floating_point_range), list(want.integer_range)), name
    finally:
        node.destroy_node()


def test_the_simulator_declares_its_table_by_the_same_mechanism(rclpy_context):
    """Read-only rows with ranges; a whole number for a double taken as it (as the lift node)."""
    from lift_kinematics.ros.parameters import descriptor
    from lift_kinematics.sim.node import default_urdf, LiftSimNode, PARAMETERS as SIM
    from rclpy.parameter import Parameter
    node = LiftSimNode(context=rclpy_context, namespace='/test_parameters_sim',
                       parameter_overrides=[Parameter('real_time_factor', value=10)])
    try:
        assert node.get_parameter('real_time_factor').value == 10.0
        assert node.get_parameter('urdf').value == default_urdf() != ''
        assert all(spec.read_only for spec in SIM.values())
        for name, spec in SIM.items():
            assert node.describe_parameter(name).read_only
            assert list(node.describe_parameter(name).floating_point_range) == \
                list(descriptor(spec).floating_point_range), name
        result = node.set_parameters([Parameter('lockstep', value=True)])[0]
        assert not result.successful and 'read-only' in result.reason
    finally:
        node.destroy_node()


# ---------------------------------------------------------------- a wrong type, every row
# A value of another type for each row type, as the text of a -p value or of a YAML value.
WRONG = {'double': 'fast', 'int': '2.5', 'bool': 'nope', 'string': '3.0',
         'string_array': '[1, 2]', 'double_array': "['a']"}


def _refusal(create, argv):
    """Return the StartupRefused text of creating a node by ``create`` under ``argv``, or ''.

    ``argv`` is the command line, read as the executables read theirs
    (arguments.init), in a context of its own.
    """
    import rclpy
    from lift_kinematics.ros import arguments
    from lift_kinematics.ros.run import StartupRefused
    context = rclpy.Context()
    arguments.init(argv, context=context)
    try:
        create(context=context).destroy_node()
    except StartupRefused as error:
        return str(error)
    finally:
        context.try_shutdown()
    return ''


def _wrong_types_refused(create, table, program, params_file, tmp_path):
    """Assert: each row's wrong value, by -p after the file and in a second file, is refused.

    Each time in one line naming the parameter, its source, the value and the type it needs.
    """
    base = [program, '--ros-args', '--params-file', str(params_file)]
    for name, spec in table.items():
        wrong = WRONG[spec.type]
        wrong_file = tmp_path / f'{name}.yaml'
        wrong_file.write_text(f'/**:\n  ros__parameters:\n    {name}: {wrong}\n')
        for extra, source in ((['-p', f'{name}:={wrong}'], f'-p {name}:={wrong}'),
                              (['--params-file', str(wrong_file)], str(wrong_file))):
            text = _refusal(create, base + extra)
            assert text.startswith(f'{name} must be {spec.needs()}: {source} gives the '), text
            assert text.endswith(f' {yaml.safe_load(wrong)!r}') and '\n' not in text, text


def test_every_parameter_of_the_lift_node_refuses_a_wrong_type(tmp_path):
    """tools/run_node.sh's command line (-p after the config) and a file after it."""
    from lift_kinematics.ros.node import LiftKinematicsNode
    _wrong_types_refused(LiftKinematicsNode, PARAMETERS, 'lift_kinematics_node', CONFIG_PATH,
                         tmp_path)


def test_every_parameter_of_the_simulator_refuses_a_wrong_type(tmp_path):
    """A params file of its defaults, then the wrong value (-p after it, or a second file)."""
    from lift_kinematics.sim.node import LiftSimNode, PARAMETERS as SIM
    defaults = tmp_path / 'sim.yaml'
    defaults.write_text(yaml.safe_dump(
        {'/**': {'ros__parameters': {name: spec.default for name, spec in SIM.items()}}}))
    _wrong_types_refused(LiftSimNode, SIM, 'lift_sim_node', defaults, tmp_path)


@pytest.mark.parametrize('node, argv, says', [
    ('lift', ['-p', 'max_velocty:=1.0'],
     'unknown parameter max_velocty (-p max_velocty:=1.0): did you mean max_velocity?'),
    ('lift', ['-p', 'door_open:=2.0'],
     'unknown parameter door_open (-p door_open:=2.0): did you mean door_open_time?'),
    ('sim', ['-p', 'real_time:=2.0'],
     'unknown parameter real_time (-p real_time:=2.0): did you mean real_time_factor?'),
    ('sim', ['--params-file', str(CONFIG_PATH)],
     f'unknown parameter max_velocity ({CONFIG_PATH}): did you mean'),
])
def test_a_name_of_no_parameter_is_refused_naming_the_nearest(node, argv, says):
    from lift_kinematics.ros.node import LiftKinematicsNode
    from lift_kinematics.sim.node import LiftSimNode
    create = LiftKinematicsNode if node == 'lift' else LiftSimNode
    assert _refusal(create, ['x', '--ros-args', *argv]).startswith(says)


def test_the_command_lines_last_word_is_declared(tmp_path):
    """What rcl drops is declared: a -p after the file, [] after a list, a -p after a block."""
    from lift_kinematics.ros import arguments
    from lift_kinematics.ros.node import LiftKinematicsNode
    import rclpy
    block = tmp_path / 'block.yaml'
    block.write_text('/lift_kinematics:\n  ros__parameters:\n    max_jerk: 3.0\n')
    context = rclpy.Context()
    arguments.init(['x', '--ros-args', '--params-file', str(CONFIG_PATH), '--params-file',
                    str(block), '-p', 'max_jerk:=1.5', '-p', 'max_velocity:=3', '-p',
                    'floor_names:=[]', '-p', 'floor_heights:=[]', '-p', "initial_floor:=''"],
                   context=context)
    try:
        node = LiftKinematicsNode(context=context)
        assert node.get_parameter('max_jerk').value == 1.5
        assert node.get_parameter('max_velocity').value == 3.0
        assert node._controller.floors.names == ()
        node.destroy_node()
    finally:
        context.try_shutdown()
