"""How the executables start, or refuse to, run as a person runs them (subprocesses).

``tools/run_node.sh`` with the exact command line it makes (``--params-file`` the config,
then the user's ``-p``), and ``lift_sim_node``: a parameter of the wrong type, or of a name no
parameter has, ends the node with one FATAL line saying what, where from and what it needs.
"""

from concurrent.futures import ThreadPoolExecutor
import subprocess

from support.constants import REPO
from support.nodes import NODE_EXECUTABLE, START_TIMEOUT_S
from support.sim_process import SIM_EXECUTABLE
import pytest

RUN_NODE = REPO / 'tools' / 'run_node.sh'

# The user's arguments to tools/run_node.sh, the exit status and the one FATAL line's text.
REFUSED = {
    'max_velocity:=fast': (1, "max_velocity must be a double (m/s): -p max_velocity:=fast "
                              "gives the string 'fast'"),
    'publish_rate:=abc': (1, "publish_rate must be a double (Hz): -p publish_rate:=abc gives "
                             "the string 'abc'"),
    'max_samples:=lots': (1, "max_samples must be an integer: -p max_samples:=lots gives the "
                             "string 'lots'"),
    'publish_markers:=nope': (1, 'publish_markers must be a bool (true or false): -p '
                                 "publish_markers:=nope gives the string 'nope'"),
    "initial_floor:=1": (1, "initial_floor must be a string (quote one that reads as a number "
                            "or a bool: '1'): -p initial_floor:=1 gives the integer 1"),
    'max_velocty:=1.0': (1, 'unknown parameter max_velocty (-p max_velocty:=1.0): did you '
                            'mean max_velocity?'),
    'floor_heights:=[0, 3.5]': (2, "-p floor_heights:=[0, 3.5]: cannot read '[0, 3.5]' (every "
                                   'value of a list must have one type, not double and '
                                   'integer); floor_heights must be a list of doubles (m; '
                                   'write 3.0, not 3, beside 3.5)'),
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
    """Run tools/run_node.sh -p ... for every REFUSED case at once: {case: CompletedProcess}."""
    with ThreadPoolExecutor(max_workers=len(REFUSED)) as pool:
        done = pool.map(lambda rule: run([RUN_NODE, '-p', rule]), REFUSED)
        return dict(zip(REFUSED, done))


@pytest.mark.parametrize('case', REFUSED)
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
     'you mean lockstep?'),
    (NODE_EXECUTABLE, 'max_velocity:=fast', "max_velocity must be a double (m/s): -p "
     "max_velocity:=fast gives the string 'fast'"),
])
def test_the_executables_refuse_a_wrong_parameter_in_one_fatal_line(executable, rule, says):
    done = run([executable, '--ros-args', '-p', rule])
    assert done.returncode == 1, done.stderr
    assert fatal_lines(done) == [says], done.stderr
