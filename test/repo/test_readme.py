"""The README's and docs/'s commands and examples work as written, and what they say holds.

The README's first screen: the two commands (and the quick lane), one library call, one goal;
then the node's interfaces and links. Everything else is in docs/*.md; every page's examples,
transcripts and links are checked here, wherever they live, the README's call and goal, and
its table of interfaces against a running node.
"""

import json
import os
import re
import shlex
import signal
import subprocess
import sys

from support.constants import CONFIG_VALUES as CONFIG, REPO
from support.doc_pages import (
    code_blocks, command_lines, COMMANDS, fenced, how_run, NOT_RUN, PAGES, README, SHELL_BLOCKS,
    TRANSCRIPT_PREFIX)
from support.nodes import START_TIMEOUT_S
from support.sim_clock import RunningClock
import numpy as np
import pytest
import yaml

from lift_kinematics import LiftLimits, MotionState, plan_move
from lift_kinematics.cli import build_parser

README_MAX_LINES = 75  # the first screen, the table of interfaces, the links
FIRST_SCREEN_LINES = 30  # what a terminal shows without scrolling


def the_block(language, keyword):
    """Return the one fenced block of ``language``, over all pages, that holds ``keyword``."""
    (block,) = [block for block in code_blocks(language) if keyword in block]
    return block


def test_first_lines_give_the_two_commands():
    """The first code block, under the title: run the node, run the tests, the quick lane."""
    first = README.split('\n\n', 2)[1]
    commands = [line.split('#')[0].strip() for line in first.splitlines()[1:-1]]
    assert commands == ['tools/run_node.sh', 'tools/run_tests.sh', 'tools/run_tests.sh --quick']
    assert all((REPO / command.split()[0]).exists() for command in commands)
    assert '"${1:-}" = --quick' in (REPO / 'tools' / 'run_tests.sh').read_text()
    ci = (REPO / '.ci' / 'run').read_text()
    assert 'tools/run_tests.sh' in ci


def test_first_screen_shows_a_call_and_a_goal_before_the_table():
    """Under the commands, the library call and the goal, all above the table of interfaces."""
    lines = README.splitlines()
    table = lines.index("## The node's interfaces")
    call = lines.index('```python')
    goal = next(i for i, line in enumerate(lines) if line.startswith('ros2 action send_goal '))
    assert call < goal < table < FIRST_SCREEN_LINES


def test_readme_library_call_runs():
    """The README's call plans the paper's example and shows its condition and t1..t7."""
    (example,) = re.findall(r'^```python\n(.*?)^```', README, flags=re.S | re.M)
    namespace = {}
    exec(compile(example, 'README call', 'exec'), namespace)  # noqa: S102
    journey = namespace['journey']
    condition, times = re.search(r"# '(\w)', t1\.\.t7 = (\[.*\]) s$", example, re.M).groups()
    assert (journey.condition, journey.switch_times.tolist()) == (condition, json.loads(times))
    assert (condition, json.loads(times)) == ('A', [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2])


def test_readme_is_one_screen():
    """The README stays one screen; the rest lives in docs/, which it links, every page."""
    assert len(README.splitlines()) <= README_MAX_LINES
    linked = set(re.findall(r'\]\((docs/[\w.-]+\.md)', README))
    assert linked == {page for page in PAGES if page.startswith('docs/')}


def slug(heading):
    """Return GitHub's anchor of a Markdown heading's text."""
    return re.sub(r'[^\w\- ]', '', heading.strip().lower()).replace(' ', '-')


def anchors(text):
    """Return the anchors of every heading of a page (fenced code left out)."""
    prose = re.sub(r'^```.*?^```', '', text, flags=re.S | re.M)
    return {slug(heading) for heading in re.findall(r'^#+ (.+)$', prose, flags=re.M)}


def test_slug_is_githubs():
    """The anchors the links use are GitHub's: code, colons and apostrophes dropped."""
    assert slug("Corrections to the paper's text") == 'corrections-to-the-papers-text'
    assert slug('Goals: `~/go_to_floor`') == 'goals-go_to_floor'
    assert slug('`~/journey`: the announcements') == 'journey-the-announcements'


def test_every_relative_link_resolves():
    """Every link to a file of the repo names one that exists, and its anchor a heading there."""
    checked = 0
    for page, text in PAGES.items():
        prose = re.sub(r'^```.*?^```', '', text, flags=re.S | re.M)
        for target in re.findall(r'\]\(([^)\s]+)\)', prose):
            if re.match(r'[a-z]+://', target):
                continue
            path, _, anchor = target.partition('#')
            file = (REPO / page).parent / path if path else REPO / page
            assert file.resolve().is_file(), f'{page}: link to {target}: no such file'
            if anchor:
                assert anchor in anchors(file.read_text()), f'{page}: link to {target}: no anchor'
            checked += 1
    assert checked >= 30


def test_library_example_runs():
    """The library example runs and shows what its comments say."""
    example = the_block('python', 'start_delay=0.3)')
    namespace = {}
    exec(compile(example, 'library example', 'exec'), namespace)  # noqa: S102
    journey = namespace['journey']
    assert journey.condition == 'A'
    assert journey.switch_times.tolist() == [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2]
    assert namespace['grid'].time.size == 621


def test_motion_example_runs():
    """The motion example runs and shows what its comments say."""
    example = the_block('python', 'plan_move(state, target=17.5')
    namespace = {}
    exec(compile(example, 'motion example', 'exec'), namespace)  # noqa: S102
    motion, limits, state = namespace['motion'], namespace['limits'], namespace['state']
    assert round(motion.duration, 4) == 7.4870
    expected = [0.3, 1.14, 1.64, 4.487, 4.987, 6.987, 7.487]
    assert np.round(motion.switch_times, 3).tolist() == expected
    assert namespace['s'].position.tolist() == [3.5, 17.5]
    assert round(namespace['stopping_position'](state, limits), 4) == 4.8241
    assert namespace['plan_stop'](state, limits).duration == pytest.approx(1.94, abs=1e-12)
    back = namespace['back']
    assert np.min(back.sample(np.linspace(0.0, back.duration, 1001)).velocity) < 0.0
    assert namespace['again'].sample(namespace['again'].duration).position == 10.0
    vectorised = namespace['stopping_position'](MotionState(0.0, np.array([0.5, 1.0, 2.5]),
                                                            0.0), limits)
    np.testing.assert_allclose(vectorised, [0.25, 0.75, 3.75], rtol=0, atol=1e-15)


def test_arrival_example_runs():
    """The arrival-times example runs; each duration is plan_move's, no motion leaves."""
    example = the_block('python', 'arrival_times(')
    namespace = {}
    exec(compile(example, 'arrival example', 'exec'), namespace)  # noqa: S102
    result, cars, heights = namespace['result'], namespace['cars'], namespace['heights']
    assert result.duration.shape == (2, 5) and not result.leaves_shaft.any()
    for i in range(2):
        state = MotionState(*(float(x[i, 0]) for x in cars))
        for k, height in enumerate(heights.tolist()):
            want = plan_move(state, height, LiftLimits(2.5, 1.0, 2.0)).duration
            assert result.duration[i, k] == pytest.approx(want, rel=1e-12)


TRANSCRIPTS = [block for block in code_blocks('') if block.startswith(TRANSCRIPT_PREFIX)]


def test_the_transcripts_are_found():
    """The worked example and both kinds of bad argument are shown as transcripts."""
    commands = [block.splitlines()[0] for block in TRANSCRIPTS]
    assert commands == ['$ lift-kinematics plan abc', '$ lift-kinematics plan 8 -v -1',
                        '$ lift-kinematics plan 8']


@pytest.mark.parametrize('transcript', TRANSCRIPTS,
                         ids=[block.splitlines()[0] for block in TRANSCRIPTS])
def test_cli_transcript_matches(transcript):
    """Each transcript is what the command prints (stdout, then stderr), and its exit status.

    A bad argument exits 2: argparse's usage line, then the error, for a malformed command
    line; the error alone, one line, for a value the library refuses.
    """
    command, *expected = transcript.rstrip('\n').splitlines()
    arguments = shlex.split(command[len(TRANSCRIPT_PREFIX):])
    done = subprocess.run([sys.executable, '-m', 'lift_kinematics.cli', *arguments],
                          capture_output=True, text=True, timeout=60, cwd=REPO)
    assert (done.stdout + done.stderr).splitlines() == expected
    bad = bool(done.stderr)
    assert done.returncode == (2 if bad else 0), done.stderr
    assert 'Traceback' not in done.stderr
    if bad:
        assert expected[-1].startswith(f'lift-kinematics {arguments[0]}: error: ')
        # argparse's usage (wrapped as it grows long), then the error; or the error alone.
        assert (expected[0].startswith('usage: ')) == (len(expected) > 1)


def test_cli_synopsis_lists_every_bag_option():
    """The synopsis of the bag commands names every option each one takes (cli.py's parser)."""
    synopsis = the_block('', 'lift-kinematics check-bag BAG')
    lines = {line.split()[1]: line for line in synopsis.splitlines()}
    commands = next(action for action in build_parser()._actions
                    if action.dest == 'command').choices
    for name in ('record', 'check-bag', 'reindex', 'ride-quality'):
        options = [max(action.option_strings, key=len) for action in commands[name]._actions
                   if action.option_strings and action.dest != 'help']
        assert all(re.search(rf'\[{option}\b', lines[name]) for option in options), (
            name, options, lines[name])
    assert set(commands) <= set(lines)


# ---------------------------------------------------------------- every example, run
# Each Python example that talks to a node, and each block of ros2 commands, runs twice in a
# row against a fresh node (default name, the config; an RMF lift, lift_1, for rmf.md's):
# what a new user meets, and what the first run leaves behind for the second. The commands
# that start nodes: test_readme_starts.py.
EXAMPLE_TIMEOUT_S = 4 * START_TIMEOUT_S
RMF_PARAMS = {'rmf_lift_name': 'lift_1'}
CLIENTS = [block for block in code_blocks('python') if 'import rclpy' in block]
ROS2_BLOCKS = [block for block in SHELL_BLOCKS
               if any(how_run(command) == 'ros2' for command in command_lines(block))]


def client_name(block):
    """Return the node name a Python client example creates (its id)."""
    return re.search(r"(?:Node|create_node)\('(\w+)'\)", block)[1]


def test_every_example_is_run_or_says_why_not():
    """Every block of every page: a runner here or in test_readme_starts, or a NOT_RUN reason."""
    assert [command for command in COMMANDS if how_run(command) == 'unknown'] == []
    used = {prefix for prefix in NOT_RUN for command in COMMANDS if command.startswith(prefix)}
    assert used == set(NOT_RUN)  # no reason left for an example that is gone
    languages = {language for text in PAGES.values() for language, _ in fenced(text)}
    assert languages == {'', 'python', 'xml'}  # xml: a URDF fragment (ros2_control.md)
    assert {client_name(block) for block in CLIENTS} == set(CHECKS)  # each checked below


# The examples' journeys run under sim time this many times faster than real time: what they
# show does not depend on the pace (the car's own tests check its timing).
EXAMPLE_CLOCK_SPEED = 4.0


@pytest.fixture
def fresh_node(start_lift_node, ros_probe, rclpy_context):
    """Return ``start(params)``: the default node, stopped (cleanly) at the test's end.

    The node runs under sim time, on a clock EXAMPLE_CLOCK_SPEED times wall time; ``start``
    returns once the node's clock runs (its ~/reference stamped by it), as a user's node's does.
    """
    from lift_kinematics_interfaces.msg import LiftReference
    started = []

    def start(params=None):
        node = start_lift_node('lift_kinematics', params={'use_sim_time': True, **(params or {})})
        started.append(node)
        references = ros_probe.subscribe(LiftReference, node.topic('reference'), 10)
        assert ros_probe.spin_until(lambda: any(
            message.header.stamp.sec > 0 for message in references.messages)), 'no clock'
        references.close()
        return node

    with RunningClock(rclpy_context, f'readme_clock_{os.getpid()}', EXAMPLE_CLOCK_SPEED):
        yield start
        for node in started:
            node.stop().assert_clean(node.fqn)


def run_example(block):
    """Run a Python example to its end; return its output lines."""
    done = subprocess.run([sys.executable, '-c', block], capture_output=True, text=True,
                          timeout=EXAMPLE_TIMEOUT_S, cwd=REPO)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def watch(block, count=2):
    """Run a Python example that runs until Ctrl-C: its first ``count`` lines, then SIGINT."""
    process = subprocess.Popen([sys.executable, '-u', '-c', block], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        lines = [process.stdout.readline().rstrip('\n') for _ in range(count)]
    finally:
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=EXAMPLE_TIMEOUT_S)
    assert process.returncode == 0 and 'Traceback' not in stderr, stderr
    return lines


def estimate_lines(position):
    """Return the estimate example's lines of floors 2 and 5 for a car at rest at ``position``."""
    heights = dict(zip(CONFIG['floor_names'], CONFIG['floor_heights']))
    limits = LiftLimits(CONFIG['max_velocity'], CONFIG['max_acceleration'], CONFIG['max_jerk'])
    lines = []
    for floor in ('2', '5'):
        arrival = plan_move(MotionState(position, 0.0, 0.0), heights[floor], limits).duration
        lines.append(f'{floor}: arrives in {arrival:.3f} s, door open in '
                     f'{arrival + CONFIG["door_open_time"]:.3f} s')
    return lines


def check_plan_journey(runs):
    """Check the PlanJourney client: 8 m, then 8 m more from where the first journey ended."""
    for lines, end in zip(runs, (8.0, 16.0)):
        assert lines[0].startswith('True condition A')
        assert lines[1] == 'switch times: [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2]'
        assert lines[2].endswith(f'last at position {end} m')


def check_go_to_floor(runs):
    """Check the GoToFloor client: to floor 5 with feedback, then at floor 5 already (none)."""
    first, second = runs
    assert first[0] == "True arrived at floor '5' 5 18.5"
    count, last = re.fullmatch(r'(\d+) feedback messages, the last ([0-9.]+) m to go',
                               first[1]).groups()
    assert int(count) >= 30 and float(last) < 1.0  # >= 10 Hz over a journey of 6 s or more
    assert second == ["True the car is at floor '5' 5 18.5",
                      'no feedback: the car was at the floor']


def check_lift_request(runs):
    """Check the LiftRequest client, twice: at '2', the door open, then the session ended."""
    assert runs == [["lift_1 at '2', door open, session 'robot_1'", 'session ended']] * 2


def check_watcher(runs):
    """Check the LiftState watcher: the lift at rest at G, free."""
    assert runs == [["lift_1: at 'G' for '', stopped, door closed, session ''"] * 2] * 2


def check_estimate(runs):
    """Check the estimate client: floors 2 and 5 from G, the roof refused (the car stays)."""
    for lines in runs:
        assert lines[:3] == ['True 2 of 3 floors estimated; 1 refused',
                             *estimate_lines(CONFIG['floor_heights'][1])]
        assert lines[3].startswith("roof: goal to floor 'roof' refused: unknown floor 'roof'")


CHECKS = {'lift_client': check_plan_journey, 'lift_goal_client': check_go_to_floor,
          'lift_request_example': check_lift_request, 'lift_state_watcher': check_watcher,
          'estimate_example': check_estimate}


@pytest.mark.parametrize('block', CLIENTS, ids=client_name)
def test_a_python_client_example_runs_twice_against_a_fresh_node(fresh_node, block):
    fresh_node(RMF_PARAMS if 'rmf_lift_msgs' in block else None)
    if 'rclpy.spin(node)' in block:  # until Ctrl-C
        runs = [watch(block) for _ in range(2)]
    else:
        runs = [run_example(block) for _ in range(2)]
    CHECKS[client_name(block)](runs)


@pytest.mark.parametrize('block', ROS2_BLOCKS, ids=lambda block: block.split()[1:3])
def test_a_block_of_ros2_commands_runs_twice_against_a_fresh_node(fresh_node, ros_probe,
                                                                  block):
    """By the stand-in of the ros2 CLI: every call answered with success, a message echoed."""
    from lift_kinematics_interfaces.msg import CarState
    from support.ros2_cli import run
    node = fresh_node(RMF_PARAMS if '/lift_requests' in block else None)
    states = ros_probe.subscribe(CarState, node.topic('car_state'), 10)
    for _ in range(2):
        for command in command_lines(block):
            if how_run(command) == 'ros2':
                answer = run(ros_probe, command)
                assert getattr(answer, 'success', True), (command, answer)
        # At rest again, as a person would find it next (a journey refuses another start).
        del states.messages[:]
        assert ros_probe.spin_until(lambda: states.messages and states.messages[-1]
                                    .motion_state == CarState.STOPPED)


CLI_COMMANDS = [command for command in COMMANDS if how_run(command) == 'cli']


@pytest.mark.parametrize('command', CLI_COMMANDS)
def test_a_cli_command_runs_twice(command, tmp_path):
    """docs/cli.md's synopsis, optional parts left out: exit 0, twice, in a folder of its own.

    The bag commands' synopsis (BAG, not a bag) is checked for its options above.
    """
    words = shlex.split(re.sub(r'\s*\[[^]]*\]', '', command))
    (tmp_path / 'config').symlink_to(REPO / 'config')  # the relative config path
    for _ in range(2):
        done = subprocess.run([sys.executable, '-m', 'lift_kinematics.cli', *words[1:]],
                              capture_output=True, text=True, timeout=60, cwd=tmp_path)
        assert done.returncode == 0 and not done.stderr, (command, done.stderr)


def readme_goal():
    """Return the README's goal: (action name, action type, the goal's fields)."""
    (line,) = [line for line in README.splitlines() if line.startswith('ros2 action send_goal ')]
    action, action_type, fields = shlex.split(line)[3:]
    return action, action_type, yaml.safe_load(fields)


def test_readme_goal_reaches_its_floor(fresh_node, ros_probe):
    """The README's goal is the table's action, with its fields; sent as written, it arrives."""
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    fresh_node()
    action, action_type, fields = readme_goal()
    assert action == '/lift_kinematics/go_to_floor'
    assert interface_table()['go_to_floor'][:2] == ('action', action_type)
    assert set(fields) <= set(GoToFloor.Goal.get_fields_and_field_types())
    client = ActionClient(ros_probe.node, GoToFloor, action)
    try:
        assert ros_probe.spin_until(client.server_is_ready), 'no ~/go_to_floor'
        sent = client.send_goal_async(GoToFloor.Goal(**fields))
        assert ros_probe.spin_until(sent.done) and sent.result().accepted
        done = sent.result().get_result_async()
        assert ros_probe.spin_until(done.done), 'no result'
        result = done.result().result
        assert (result.success, result.floor) == (True, fields['floor']), result.message
    finally:
        client.destroy()


def interface_table():
    """Return the README's interface table: {name: (kind, type, QoS word)}."""
    rows = re.findall(r'^\| `~/(\w+)` \| (\w+) \| `([\w/]+)` \| ([\w ]+) \|', README, flags=re.M)
    return {name: (kind, msg_type, qos) for name, kind, msg_type, qos in rows}


# What each QoS word of the table means for a topic's publisher: reliability, durability.
QOS_WORDS = {
    'reliable': ('RELIABLE', 'VOLATILE'),
    'transient local': ('RELIABLE', 'TRANSIENT_LOCAL'),
}
# The parameter services rclpy gives every node (not in the table).
PARAMETER_SERVICES = {'describe_parameters', 'get_parameter_types', 'get_parameters',
                      'get_type_description', 'list_parameters', 'set_parameters',
                      'set_parameters_atomically'}


def node_interfaces(probe, node_name):
    """Return {private name: (kind, type)} of what node ``/node_name`` offers on the graph."""
    from rclpy.action import get_action_server_names_and_types_by_node
    prefix = f'/{node_name}/'
    node = probe.node
    found = {}
    for kind, names_and_types in (
            ('topic', node.get_publisher_names_and_types_by_node(node_name, '/')),
            ('service', node.get_service_names_and_types_by_node(node_name, '/')),
            ('action', get_action_server_names_and_types_by_node(node, node_name, '/'))):
        for name, types in names_and_types:
            private = name[len(prefix):] if name.startswith(prefix) else None
            if private is None or '/_action/' in name or private in PARAMETER_SERVICES:
                continue
            (found[private],) = [(kind, msg_type) for msg_type in types]
    return found


def discovered(probe, node_name):
    """Return :func:`node_interfaces`, or None while the probe has not discovered the node."""
    from rclpy.node import NodeNameNonExistentError
    try:
        return node_interfaces(probe, node_name)
    except NodeNameNonExistentError:
        return None


def test_interface_table_is_what_the_node_offers(fresh_node, ros_probe):
    """Every service, action and topic of the node, with its type and QoS, and nothing else."""
    fresh_node()
    table = interface_table()
    assert len(table) == README.count('\n| `~/')  # every row parsed
    expected = {name: (kind, msg_type) for name, (kind, msg_type, _) in table.items()}
    ros_probe.spin_until(lambda: discovered(ros_probe, 'lift_kinematics') == expected)
    assert node_interfaces(ros_probe, 'lift_kinematics') == expected
    for name, (kind, _, qos) in table.items():
        if kind != 'topic':
            continue
        (publisher,) = ros_probe.node.get_publishers_info_by_topic(f'/lift_kinematics/{name}')
        profile = publisher.qos_profile
        assert (profile.reliability.name, profile.durability.name) == QOS_WORDS[qos], name
