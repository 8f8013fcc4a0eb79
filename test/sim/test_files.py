"""The files simulators and ros2_control plug in: URDF, controllers, launch (no ROS started).

The URDF's joint and limits must equal what the node's config says (rating, frame, joint
name, travel); the controllers must name that joint and interfaces the URDF offers; the
launch files must compile and start this package's nodes with the documented arguments
(sim.launch.py is evaluated with stand-ins of the launch packages:
test/support/launch_description.py).
"""

import ast
import re
import shlex
import subprocess
from pathlib import Path
import xml.etree.ElementTree as ElementTree

import pytest
import yaml
from support.constants import CONFIG_VALUES as CONFIG, REPO

URDF = REPO / 'urdf' / 'lift_car.urdf'
CONTROLLERS = REPO / 'config' / 'controllers.yaml'
LAUNCH = REPO / 'launch' / 'lift_kinematics.launch.py'
JOINT = 'lift_car_joint'


def expected_travel():
    """Return (lower, upper) of the joint in m: the lowest and highest of the config's floors."""
    floors = CONFIG['floor_heights']
    return min(floors), max(floors)


@pytest.fixture(scope='module')
def robot():
    return ElementTree.parse(URDF).getroot()


def the_joint(robot):
    (joint,) = [j for j in robot.findall('joint') if j.get('name') == JOINT]
    return joint


def control_joint(robot):
    (system,) = robot.findall('ros2_control')
    (joint,) = system.findall('joint')
    return system, joint


def interface_limits(joint, kind, name):
    """Return {param name: float} of the joint's ``kind`` interface ``name``."""
    (interface,) = [i for i in joint.findall(kind) if i.get('name') == name]
    return {p.get('name'): float(p.text) for p in interface.findall('param')}


def test_urdf_joint_joins_shaft_frame_and_car(robot):
    """Prismatic, up (+z, REP 103), from the link named as the node's frame_id to the car."""
    assert robot.tag == 'robot'
    links = {link.get('name') for link in robot.findall('link')}
    joint = the_joint(robot)
    assert joint.get('type') == 'prismatic'
    assert joint.find('parent').get('link') == CONFIG['frame_id']
    assert joint.find('child').get('link') == 'lift_car'
    assert {CONFIG['frame_id'], 'lift_car'} <= links
    assert [float(x) for x in joint.find('axis').get('xyz').split()] == [0.0, 0.0, 1.0]
    assert JOINT == CONFIG['joint_name']


def test_urdf_limits_equal_the_config(robot):
    """<limit> velocity is the rated max_velocity; lower/upper the shaft's travel."""
    limit = the_joint(robot).find('limit')
    assert float(limit.get('velocity')) == CONFIG['max_velocity']
    assert (float(limit.get('lower')), float(limit.get('upper'))) == expected_travel()
    assert float(limit.get('effort')) > 0.0  # required by URDF
    assert limit.get('acceleration') is None  # not a URDF attribute: see the URDF comment


def test_ros2_control_block(robot):
    """Mock hardware; position and velocity commands bounded as the <limit>; P, V, A states."""
    system, joint = control_joint(robot)
    assert system.find('hardware/plugin').text.strip() == 'mock_components/GenericSystem'
    assert joint.get('name') == JOINT
    assert {i.get('name') for i in joint.findall('command_interface')} == \
        {'position', 'velocity'}
    assert {i.get('name') for i in joint.findall('state_interface')} == \
        {'position', 'velocity', 'acceleration'}
    lower, upper = expected_travel()
    assert interface_limits(joint, 'command_interface', 'position') == \
        {'min': lower, 'max': upper}
    assert interface_limits(joint, 'command_interface', 'velocity') == \
        {'min': -CONFIG['max_velocity'], 'max': CONFIG['max_velocity']}


def test_controllers_drive_the_urdf_joint(robot):
    """Both controllers name the joint; the trajectory controller's interfaces exist."""
    config = yaml.safe_load(CONTROLLERS.read_text())
    manager = config['controller_manager']['ros__parameters']
    assert manager['joint_trajectory_controller']['type'] == \
        'joint_trajectory_controller/JointTrajectoryController'
    assert manager['velocity_controller']['type'] == \
        'velocity_controllers/JointGroupVelocityController'
    assert manager['update_rate'] == CONFIG['publish_rate']
    trajectory = config['joint_trajectory_controller']['ros__parameters']
    velocity = config['velocity_controller']['ros__parameters']
    assert trajectory['joints'] == velocity['joints'] == [JOINT]
    assert trajectory['interpolation_method'] == 'splines'
    assert trajectory['allow_nonzero_velocity_at_trajectory_end'] is False
    _, joint = control_joint(robot)
    offered = {kind: {i.get('name') for i in joint.findall(kind)}
               for kind in ('command_interface', 'state_interface')}
    assert set(trajectory['command_interfaces']) <= offered['command_interface']
    assert set(trajectory['state_interfaces']) <= offered['state_interface']
    assert 'velocity' in offered['command_interface']  # what the velocity controller claims


def launch_calls():
    """Return {callee name: [keyword dicts and first positional constants]} of the launch file."""
    tree = ast.parse(LAUNCH.read_text(), str(LAUNCH))
    calls = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            keywords = {k.arg: k.value.value for k in node.keywords
                        if isinstance(k.value, ast.Constant)}
            if node.args and isinstance(node.args[0], ast.Constant):
                keywords['_first'] = node.args[0].value
            calls.setdefault(node.func.id, []).append(keywords)
    return calls, tree


def test_launch_file_compiles_and_starts_the_node():
    """It compiles, defines generate_launch_description, declares the arguments, starts us."""
    compile(LAUNCH.read_text(), str(LAUNCH), 'exec')
    calls, tree = launch_calls()
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in functions
    arguments = {call['_first'] for call in calls['DeclareLaunchArgument']}
    assert arguments == {'namespace', 'node_name', 'config', 'use_sim_time'}
    (node,) = calls['Node']
    assert (node['package'], node['executable']) == ('lift_kinematics', 'lift_kinematics_node')
    setup = (REPO / 'setup.py').read_text()
    assert 'lift_kinematics_node = lift_kinematics.ros.entry:main' in setup
    configured = [call['_first'] for call in calls['LaunchConfiguration']]
    assert set(configured) == arguments  # each argument is used
    assert (REPO / 'config' / 'lift_kinematics.yaml').is_file()  # the default config's source


def test_share_files_are_installed():
    """tools/setup.sh installs setup.py's data files: the share/ folder holds ours."""
    from ament_index_python.packages import get_package_share_directory
    share = Path(get_package_share_directory('lift_kinematics'))
    for data in ('urdf/lift_car.urdf', 'config/controllers.yaml',
                 'launch/lift_kinematics.launch.py', 'launch/sim.launch.py',
                 'config/lift_kinematics.yaml'):
        assert (share / data).is_file(), data


SIM_LAUNCH = REPO / 'launch' / 'sim.launch.py'
COMMAND_OUTPUTS = {'trajectory': 'joint_trajectory', 'velocity': 'velocity_command'}


def sim_launch(**arguments):
    """Return the simulator and lift node sim.launch.py starts for ``arguments``."""
    from support.launch_description import describe
    sim, lift = describe(SIM_LAUNCH, **arguments).nodes
    return sim, lift


def test_sim_launch_declares_its_arguments():
    """It compiles; command and lockstep offer their choices; the defaults free-run at 1x."""
    from support.launch_description import describe
    compile(SIM_LAUNCH.read_text(), str(SIM_LAUNCH), 'exec')
    description = describe(SIM_LAUNCH)
    assert description.values == {'command': 'trajectory', 'node_name': 'lift_kinematics',
                                  'real_time_factor': '1.0', 'lockstep': 'false'}
    assert description.arguments['command'].choices == list(COMMAND_OUTPUTS)
    assert description.arguments['lockstep'].choices == ['true', 'false']
    setup = (REPO / 'setup.py').read_text()
    for node in description.nodes:
        assert node.package == 'lift_kinematics'
        assert f'{node.executable} = lift_kinematics.' in setup


@pytest.mark.parametrize('arguments, says', [
    ({'command': 'effort'}, "argument 'command': 'effort' is not one of"),
    ({'lockstep': 'yes'}, "argument 'lockstep': 'yes' is not one of"),
    ({'use_sim_time': 'true'}, "declares no argument ['use_sim_time']"),
])
def test_sim_launch_refuses_arguments(arguments, says):
    from support.launch_description import describe, LaunchRefused
    with pytest.raises(LaunchRefused, match=re.escape(says)):
        describe(SIM_LAUNCH, **arguments)


@pytest.mark.parametrize('command', list(COMMAND_OUTPUTS))
@pytest.mark.parametrize('node_name', ['lift_kinematics', 'car_2'])
def test_sim_launch_wires_the_simulator_to_the_node(command, node_name):
    """The simulator's command topic of each mode is the node's output; the node follows it.

    The node: the installed config with use_sim_time, measured states on the simulator's
    /joint_states, only the output the drive follows; the config's max_tracking_error in
    trajectory mode, a larger one for a velocity drive's lag.
    """
    from ament_index_python.packages import get_package_share_directory
    from lift_kinematics.sim import node as sim_node
    from lift_kinematics.sim.car import DEFAULT_NATURAL_FREQUENCY
    sim, lift = sim_launch(command=command, node_name=node_name, lockstep='true',
                           real_time_factor='10.0')
    assert (sim.executable, sim.name, sim.namespace) == ('lift_sim_node', 'lift_sim', None)
    assert sim.parameters == [{'command': command, 'real_time_factor': 10.0, 'lockstep': True}]
    remaps = dict(sim.remappings)
    subscribed = {'trajectory': sim_node.TRAJECTORY_TOPIC, 'velocity': sim_node.VELOCITY_TOPIC}
    assert remaps == {subscribed[mode]: f'/{node_name}/{output}'
                      for mode, output in COMMAND_OUTPUTS.items()}
    assert (lift.executable, lift.name, lift.namespace) == \
        ('lift_kinematics_node', node_name, None)
    config, overrides = lift.parameters
    share = Path(get_package_share_directory('lift_kinematics'))
    assert Path(config) == share / 'config' / 'lift_kinematics.yaml'
    assert yaml.safe_load(Path(config).read_text())['/**']['ros__parameters'] == CONFIG
    # lift_sim_node publishes joint_states in the root namespace, not the node's own topic.
    assert overrides['measured_joint_states'] == '/joint_states' != f'/{node_name}/joint_states'
    assert overrides['use_sim_time'] is True
    assert {key for key in overrides if key.startswith('publish_')} == \
        {'publish_joint_trajectory', 'publish_velocity_command'}
    assert overrides[f'publish_{COMMAND_OUTPUTS[command]}'] is True
    assert not any(value for key, value in overrides.items()
                   if key.startswith('publish_') and key != f'publish_{COMMAND_OUTPUTS[command]}')
    # The velocity drive lags one held command's T v / 2 plus its PI loop's a / w^2 even in
    # lockstep, and a free-running one the command's latency too: more than the config's.
    lag = (CONFIG['max_velocity'] / CONFIG['publish_rate'] / 2
           + CONFIG['max_acceleration'] / DEFAULT_NATURAL_FREQUENCY ** 2)
    expected = {'use_sim_time', 'measured_joint_states', 'publish_joint_trajectory',
                'publish_velocity_command'}
    if command == 'velocity':
        assert overrides['max_tracking_error'] > max(CONFIG['max_tracking_error'], lag)
        expected.add('max_tracking_error')
    assert set(overrides) == expected
    # The simulator's defaults suit the node: /clock at least as often as the stream ticks,
    # one velocity command per tick, the car starting at the config's initial floor.
    defaults = {name: spec.default for name, spec in sim_node.PARAMETERS.items()}
    assert defaults['clock_rate'] >= CONFIG['publish_rate']
    assert defaults['command_period'] == 1.0 / CONFIG['publish_rate']
    floors = dict(zip(CONFIG['floor_names'], CONFIG['floor_heights']))
    assert defaults['initial_position'] == floors[CONFIG['initial_floor']]


RUN_SIM = REPO / 'tools' / 'run_sim.sh'


def started(argv):
    """Return (executable, node name, {parameter: value}, remaps) of a node's command line.

    The parameters as the node reads its ROS arguments (files and -p, the last winning).
    """
    from lift_kinematics.ros.arguments import read
    rules = [argv[i + 1] for i, flag in enumerate(argv) if flag in ('-r', '--remap')]
    name = next(rule.split(':=')[1] for rule in rules if rule.startswith('__node:='))
    overrides = read(argv).overrides(f'/{name}')
    return (Path(argv[0]).name, name,
            {key: override.parameter.value for key, override in overrides.items()},
            sorted(rule for rule in rules if not rule.startswith('__node:=')))


@pytest.mark.parametrize('command', list(COMMAND_OUTPUTS))
@pytest.mark.parametrize('node_name, lockstep, real_time_factor', [
    ('lift_kinematics', 'false', '1.0'), ('car_2', 'true', '10.0')])
def test_run_sim_starts_what_sim_launch_starts(tmp_path, command, node_name, lockstep,
                                               real_time_factor):
    """tools/run_sim.sh --print: the two nodes, their parameters and remaps, as the launch's."""
    from support.launch_description import command_line
    options = ['--command', command, '--node-name', node_name, '--real-time-factor',
               real_time_factor] + (['--lockstep'] if lockstep == 'true' else [])
    printed = subprocess.run([RUN_SIM, '--print', *options], capture_output=True, text=True,
                             timeout=60, check=True).stdout.splitlines()
    ours = [started(shlex.split(line)) for line in printed]
    launched = []
    for node in sim_launch(command=command, node_name=node_name, lockstep=lockstep,
                           real_time_factor=real_time_factor):
        line = command_line(node, tmp_path)
        launched.append(started([line.executable, '--ros-args', '-r', f'__node:={line.name}',
                                 *line.arguments]))
    assert ours == launched


def test_run_sim_help_is_its_usage():
    done = subprocess.run([RUN_SIM, '--help'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and not done.stderr
    assert 'tools/run_sim.sh [OPTIONS] [-- LIFT NODE ROS ARGUMENTS...]' in done.stdout
    for option in ('--command', '--node-name', '--real-time-factor', '--lockstep', '--print'):
        assert f'  {option}' in done.stdout
    wrong = subprocess.run([RUN_SIM, '--command', 'effort'], capture_output=True, text=True,
                           timeout=60)
    assert (wrong.returncode, wrong.stderr) == (2, 'run_sim.sh: --command is trajectory or '
                                                'velocity, not effort (tools/run_sim.sh '
                                                '--help)\n')
