"""How the executables start, or refuse to, run as a person runs them (subprocesses).

``tools/run_node.sh`` with the exact command line it makes (``--params-file`` the config,
then the user's ``-p``), and ``lift_sim_node``: a parameter of the wrong type, or of a name no
parameter has, ends the node with one FATAL line saying what, where from and what it needs.
A node started beside one of its full name, or an RMF lift beside one of its lift name,
refuses to start after its look at the graph (``discovery_wait``), in one line. ``--help``
gives the usage instead of starting.
"""

from concurrent.futures import ThreadPoolExecutor
import subprocess

from lift_kinematics.car.parameters import DISCOVERY_WAIT_S, PARAMETERS
from lift_kinematics.ros.duplicates import LIFT_STATE_PERIOD_S
from support.constants import REPO
from support.nodes import NODE_EXECUTABLE, START_TIMEOUT_S
from support.sim_process import SIM_EXECUTABLE
import pytest

pytest_plugins = ('support.sim_process',)  # the start_sim fixture

RUN_NODE = REPO / 'tools' / 'run_node.sh'
# The parameter that makes a test's node look for another of its name (the default's look).
LOOK = {'discovery_wait': DISCOVERY_WAIT_S}
# A node that must refuse looks longer: it stops at the first sight, so this costs nothing
# unless discovery is slow, and a loaded machine (a full suite on two workers) once took
# longer than the default 3.5 s to show the first node (docs/node.md: slow network, raise it).
REFUSING_LOOK_S = 15.0
REFUSING_LOOK = {'discovery_wait': REFUSING_LOOK_S}

# The user's arguments to tools/run_node.sh, the exit status and the one FATAL line's text.
REFUSED = {
    ('-p', 'max_velocity:=fast'): (1, "max_velocity must be a double (m/s): -p "
                                      "max_velocity:=fast gives the string 'fast'"),
    ('-p', 'publish_rate:=abc'): (1, "publish_rate must be a double (Hz): -p publish_rate:=abc "
                                     "gives the string 'abc'"),
    ('-p', 'max_samples:=lots'): (1, "max_samples must be an integer: -p max_samples:=lots "
                                     "gives the string 'lots'"),
    ('-p', 'publish_markers:=nope'): (1, 'publish_markers must be a bool (true or false): -p '
                                         "publish_markers:=nope gives the string 'nope'"),
    ('-p', 'initial_floor:=1'): (1, "initial_floor must be a string (quote one that reads as a "
                                    "number or a bool: '1'): -p initial_floor:=1 gives the "
                                    'integer 1'),
    ('-p', 'max_velocty:=1.0'): (1, 'unknown parameter max_velocty (-p max_velocty:=1.0): did '
                                    'you mean max_velocity? (--help lists them all)'),
    ('-p', 'floor_heights:=[0, 3.5]'): (
        2, "-p floor_heights:=[0, 3.5]: cannot read '[0, 3.5]' (every value of a list must "
        'have one type, not double and integer); floor_heights must be a list of doubles (m; '
        'write 3.0, not 3, beside 3.5)'),
    ('max_velocity:=1.6',): (2, 'max_velocity:=1.6 needs a flag before it: a parameter is -p '
                                'max_velocity:=1.6'),
}


def run(command):
    """Run ``command`` (a list) from the repo root to its end; return the CompletedProcess."""
    return subprocess.run([str(part) for part in command], capture_output=True, text=True,
                          timeout=START_TIMEOUT_S, cwd=REPO, stdin=subprocess.DEVNULL)


def fatal_lines(done):
    """Return the text of each FATAL line of a process's stderr, after its logger's name."""
    return [line.split(']: ', 1)[1] for line in done.stderr.splitlines()
            if line.startswith('[FATAL]')]


@pytest.fixture(scope='module')
def refused():
    """Run tools/run_node.sh for every REFUSED case at once: {case: CompletedProcess}."""
    with ThreadPoolExecutor(max_workers=len(REFUSED)) as pool:
        done = pool.map(lambda arguments: run([RUN_NODE, *arguments]), REFUSED)
        return dict(zip(REFUSED, done))


@pytest.mark.parametrize('case', REFUSED, ids=' '.join)
def test_run_node_refuses_a_wrong_parameter_in_one_fatal_line(refused, case):
    """The issue's commissioning typos: no node at 2.5 m/s, one line saying why."""
    done = refused[case]
    status, says = REFUSED[case]
    assert done.returncode == status, done.stderr
    assert fatal_lines(done) == [says], done.stderr
    assert ']: ready: ' not in done.stderr + done.stdout and 'Traceback' not in done.stderr


def test_a_wrong_type_in_a_params_file_after_the_config(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    max_velocity: "fast"\n')
    done = run([RUN_NODE, '--params-file', bad])
    assert done.returncode == 1, done.stderr
    assert fatal_lines(done) == [f"max_velocity must be a double (m/s): {bad} gives the string "
                                 "'fast'"], done.stderr


@pytest.mark.parametrize('executable, rule, says', [
    (SIM_EXECUTABLE, 'real_time_factor:=fast', 'real_time_factor must be a double: -p '
     "real_time_factor:=fast gives the string 'fast'"),
    (SIM_EXECUTABLE, 'lockstepp:=true', 'unknown parameter lockstepp (-p lockstepp:=true): did '
     'you mean lockstep? (--help lists them all)'),
    (NODE_EXECUTABLE, 'max_velocity:=fast', "max_velocity must be a double (m/s): -p "
     "max_velocity:=fast gives the string 'fast'"),
])
def test_the_executables_refuse_a_wrong_parameter_in_one_fatal_line(executable, rule, says):
    done = run([executable, '--ros-args', '-p', rule])
    assert done.returncode == 1, done.stderr
    assert fatal_lines(done) == [says], done.stderr


def refusal(process):
    """Return the one FATAL line of a node that ends by itself with status 1."""
    result = process.wait_exit(START_TIMEOUT_S + REFUSING_LOOK_S)
    assert result.returncode == 1, result.stderr
    (line,) = [line.split(']: ', 1)[1] for line in result.stderr.splitlines()
               if line.startswith('[FATAL]')]
    assert ']: ready: ' not in result.stderr and 'Traceback' not in result.stderr
    return line


def test_the_same_node_twice_refuses_to_start(ros_probe, start_lift_node):
    """The second of one full name refuses; one of another name starts beside it."""
    first = start_lift_node('lift_twice', namespace='/bank_a')
    second = start_lift_node('lift_twice', namespace='/bank_a', params=REFUSING_LOOK,
                             wait=False)
    says = refusal(second)
    assert says.startswith('another node /bank_a/lift_twice is running (seen after '), says
    assert says.endswith(' s): this one does not start; to run a second lift beside it, give '
                         'this one a name of its own (-r __node:=lift_twice_2) or a namespace '
                         '(-r __ns:=/bank_b)'), says
    assert float(says.split('seen after ')[1].split(' s)')[0]) <= REFUSING_LOOK_S
    start_lift_node('lift_twice_2', namespace='/bank_a', params=LOOK)  # waits, then serves
    start_lift_node('lift_twice', namespace='/bank_b', params=LOOK)
    assert ros_probe.call(ros_probe.plan_client(first.topic('plan_journey')),
                          _plan_request()).success


def _plan_request():
    """Return a plan-only PlanJourney request."""
    from lift_kinematics_interfaces.srv import PlanJourney
    return PlanJourney.Request(distance=1.0)


def test_two_rmf_lifts_of_one_name_the_second_refuses(start_lift_node):
    """A lift name is a lift of the building: a second of it refuses; another name starts."""
    start_lift_node('rmf_first', params={'rmf_lift_name': 'lift_1'})
    second = start_lift_node('rmf_second', params={'rmf_lift_name': 'lift_1',
                                                   **REFUSING_LOOK}, wait=False)
    says = refusal(second)
    assert says.startswith("another RMF lift named 'lift_1' publishes /lift_states (seen "
                           'after '), says
    assert says.endswith(' s): this one does not start; a lift name is one lift of the '
                         'building: give each lift its own rmf_lift_name'), says
    assert float(says.split('seen after ')[1].split(' s)')[0]) <= \
        REFUSING_LOOK_S + LIFT_STATE_PERIOD_S
    start_lift_node('rmf_third', params={'rmf_lift_name': 'lift_2', **LOOK})


def test_the_same_simulator_twice_refuses_to_start(start_sim):
    start_sim('lift_sim')
    second = start_sim('lift_sim', wait=False, **REFUSING_LOOK)
    assert refusal(second).startswith('another node /lift_sim is running (seen after ')


def test_run_node_help_is_its_usage_and_starts_nothing():
    done = run([RUN_NODE, '--help'])
    assert done.returncode == 0 and not done.stderr, done.stderr  # no set-up, no node
    assert done.stdout.startswith('Set up (quick when already done), then run the '
                                  'lift_kinematics node on\nconfig/lift_kinematics.yaml:')
    assert 'tools/run_node.sh [-h | --help] [ROS ARGUMENTS...]' in done.stdout
    assert 'described in docs/node.md#parameters' in done.stdout


@pytest.mark.parametrize('executable', [NODE_EXECUTABLE, SIM_EXECUTABLE],
                         ids=lambda path: path.name)
def test_an_executables_help_lists_its_parameters_and_starts_nothing(executable):
    from lift_kinematics.sim.node import PARAMETERS as SIM
    done = run([executable, '--help'])
    assert done.returncode == 0 and not done.stderr, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == f'usage: {executable.name} [-h] [--ros-args ROS_ARGUMENT ...]'
    table = PARAMETERS if executable == NODE_EXECUTABLE else SIM
    listed = [line.split(' (')[0].strip() for line in lines if line.startswith('  ')
              and not line.startswith('   ') and ' (' in line and not line.startswith('  -')]
    assert listed == list(table)
    assert any(line.startswith('parameters (described in docs/') for line in lines)


def test_an_argument_outside_the_ros_arguments_is_refused():
    done = run([NODE_EXECUTABLE, 'max_velocity:=1.6'])
    assert done.returncode == 2 and not done.stdout
    assert done.stderr == ("lift_kinematics_node: unknown argument 'max_velocity:=1.6': it "
                           'takes ROS arguments only, after --ros-args (lift_kinematics_node '
                           '--help)\n')


def test_the_start_up_line_says_an_rmf_lift_and_its_topics(start_lift_node):
    """The lift's name and its two topics as remapped; a lift node without RMF says none."""
    lift = start_lift_node('rmf_said', params={'rmf_lift_name': 'lift_9'},
                           extra_args=['-r', '/lift_states:=/bank_a/lift_states'])
    plain = start_lift_node('rmf_unsaid')
    (ready,) = [line for line in lift.stderr().splitlines() if ']: ready: ' in line]
    assert ready.endswith("car at 0.0 m; an RMF lift, 'lift_9': requests on /lift_requests, "
                          'states on /bank_a/lift_states'), ready
    assert 'RMF' not in plain.stderr()
