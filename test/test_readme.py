"""The README's commands and examples work as written."""

import re
import subprocess
import sys

from conftest import REPO, START_TIMEOUT_S
import numpy as np
import pytest

from lift_kinematics import MotionState

README = (REPO / 'README.md').read_text()


def code_blocks(language):
    """Return the README's fenced code blocks of ``language`` ('' for untagged), in order."""
    return re.findall(rf'^```{language}\n(.*?)^```', README, flags=re.S | re.M)


def test_first_lines_give_the_two_commands():
    """The first code block, right under the title, runs the node and runs the tests."""
    first = README.split('\n\n', 2)[1]
    commands = [line.split('#')[0].strip() for line in first.splitlines()[1:-1]]
    assert commands == ['tools/run_node.sh', 'tools/run_tests.sh']
    assert all((REPO / command).exists() for command in commands)
    ci = (REPO / '.ci' / 'run').read_text()
    assert 'tools/run_tests.sh' in ci


def test_library_example_runs():
    """The library example runs and shows what its comments say."""
    (example,) = [block for block in code_blocks('python') if 'journey_time(' in block]
    namespace = {}
    exec(compile(example, 'README library example', 'exec'), namespace)  # noqa: S102
    journey = namespace['journey']
    assert journey.condition == 'A'
    assert journey.switch_times.tolist() == [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2]
    assert namespace['grid'].time.size == 621


def test_motion_example_runs():
    """The motion example runs and shows what its comments say."""
    (example,) = [block for block in code_blocks('python') if 'plan_move(' in block]
    namespace = {}
    exec(compile(example, 'README motion example', 'exec'), namespace)  # noqa: S102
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
    np.testing.assert_allclose(vectorised, [0.25, 0.75, 3.75], rtol=1e-15)


def test_cli_transcript_matches():
    """The `lift-kinematics plan 8` transcript is what the command prints."""
    transcript = README.split('    $ .venv/bin/lift-kinematics plan 8\n', 1)[1].split('\n\n')[0]
    expected = '\n'.join(line[4:] for line in transcript.splitlines())
    done = subprocess.run([sys.executable, '-m', 'lift_kinematics.cli', 'plan', '8'],
                          capture_output=True, text=True, timeout=60, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == expected.strip()


@pytest.fixture(scope='module')
def readme_node(start_lift_node):
    """Start the node the README's client examples talk to (default name, the YAML)."""
    return start_lift_node('lift_kinematics')


def run_client_example(keyword):
    """Run the README's Python block that holds ``keyword``; return its output lines."""
    (example,) = [block for block in code_blocks('python') if keyword in block]
    done = subprocess.run([sys.executable, '-c', example], capture_output=True, text=True,
                          timeout=4 * START_TIMEOUT_S, cwd=REPO)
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
