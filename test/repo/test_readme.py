"""The README's and docs/'s commands and examples work as written, and what they say holds.

The README's first screen: the two commands (and the quick lane), one library call, one goal;
then the node's interfaces and links. Everything else is in docs/*.md; every page's examples,
transcripts and links are checked here, wherever they live, the README's call and goal, and
its table of interfaces against a running node.
"""

import json
import re
import shlex
import subprocess
import sys

from support.constants import REPO
from support.nodes import START_TIMEOUT_S
import numpy as np
import pytest
import yaml

from lift_kinematics import LiftLimits, MotionState, plan_move
from lift_kinematics.cli import build_parser

# Each page (README.md and docs/*.md) by its path from the repo root.
PAGES = {path.relative_to(REPO).as_posix(): path.read_text()
         for path in [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]}
README = PAGES['README.md']
README_MAX_LINES = 75  # the first screen, the table of interfaces, the links
FIRST_SCREEN_LINES = 30  # what a terminal shows without scrolling
# A fenced block that is a terminal transcript: '$ lift-kinematics ...', then its output.
TRANSCRIPT_PREFIX = '$ lift-kinematics '


def code_blocks(language):
    """Return every fenced code block of ``language`` ('' for untagged) of every page."""
    return [block for text in PAGES.values()
            for block in re.findall(rf'^```{language}\n(.*?)^```', text, flags=re.S | re.M)]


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
    example = the_block('python', 'plan_move(')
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
        assert (expected[0].startswith('usage: ')) == (len(expected) == 2)


def test_cli_synopsis_lists_every_bag_option():
    """The synopsis of the bag commands names every option each one takes (cli.py's parser)."""
    synopsis = the_block('', 'lift-kinematics check-bag BAG')
    lines = {line.split()[1]: line for line in synopsis.splitlines()}
    commands = next(action for action in build_parser()._actions
                    if action.dest == 'command').choices
    for name in ('record', 'check-bag', 'reindex'):
        options = [max(action.option_strings, key=len) for action in commands[name]._actions
                   if action.option_strings and action.dest != 'help']
        assert all(re.search(rf'\[{option}\b', lines[name]) for option in options), (
            name, options, lines[name])
    assert set(commands) <= set(lines)


@pytest.fixture(scope='module')
def readme_node(start_lift_node):
    """Start the node the client examples talk to (default name, the YAML)."""
    return start_lift_node('lift_kinematics')


def run_client_example(keyword):
    """Run the one Python block that holds ``keyword``; return its output lines."""
    done = subprocess.run([sys.executable, '-c', the_block('python', keyword)],
                          capture_output=True, text=True, timeout=4 * START_TIMEOUT_S, cwd=REPO)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def test_python_client_example_against_a_node(readme_node):
    """The 'From Python' example talks to a running node and sees the journey end."""
    lines = run_client_example('PlanJourney')
    assert lines[0].startswith('True condition A')
    assert lines[1] == 'switch times: [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2]'
    assert lines[2].endswith('last at position 8.0 m')


def test_action_client_example_against_a_node(readme_node):
    """The GoToFloor example sends the car to floor 5 and sees it arrive, with feedback."""
    lines = run_client_example('GoToFloor')
    assert lines[0] == "True arrived at floor '5' 5 18.5"
    count, last = re.fullmatch(r'(\d+) feedback messages, the last ([0-9.]+) m to go',
                               lines[1]).groups()
    assert int(count) >= 30 and float(last) < 1.0  # >= 10 Hz over a journey of 6 s or more


def readme_goal():
    """Return the README's goal: (action name, action type, the goal's fields)."""
    (line,) = [line for line in README.splitlines() if line.startswith('ros2 action send_goal ')]
    action, action_type, fields = shlex.split(line)[3:]
    return action, action_type, yaml.safe_load(fields)


def test_readme_goal_reaches_its_floor(readme_node, ros_probe):
    """The README's goal is the table's action, with its fields; sent as written, it arrives."""
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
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


def test_interface_table_is_what_the_node_offers(readme_node, ros_probe):
    """Every service, action and topic of the node, with its type and QoS, and nothing else."""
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
