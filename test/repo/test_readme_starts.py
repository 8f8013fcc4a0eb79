"""The docs' commands that start nodes start as written, twice (test_readme.py: the rest).

Each is started from the repo root, seen ready (each of its nodes' ready line), and stopped
with SIGINT (exit 0, no traceback); then again: what the first run leaves behind (say a node
of the same name still on the graph, which the second would refuse) must not stop the
second. Its own file, apart from test_readme.py, so two workers share the docs' tests.
"""

import os
from pathlib import Path
import shlex
import signal
import subprocess
import sys
import time

from support.constants import REPO
from support.doc_pages import COMMANDS, how_run, STARTS
from support.nodes import NODE_EXECUTABLE, START_TIMEOUT_S
import pytest

START_COMMANDS = [command for command in COMMANDS if how_run(command) == 'start']


def start_words(command):
    """Return the command line of a start command as run here (ros2 run: the venv's lib/)."""
    words = shlex.split(command)
    if words[:3] == ['ros2', 'run', 'lift_kinematics']:
        return [str(Path(sys.executable).parent.parent / 'lib' / 'lift_kinematics' / words[3]),
                *words[4:]]
    if words[0] == 'lift_kinematics_node':
        return [str(NODE_EXECUTABLE), *words[1:]]
    return words


def test_the_start_commands_are_found():
    """The run scripts, ros2 run and the node's executable, as the docs give them."""
    assert {next(prefix for prefix in STARTS if command.startswith(prefix))
            for command in START_COMMANDS} == set(STARTS)


@pytest.mark.parametrize('command', START_COMMANDS)
def test_a_command_that_starts_nodes_does_twice(command, tmp_path):
    """Started as written (from the repo root): its nodes say ready, SIGINT ends it with 0."""
    ready = next(count for prefix, count in STARTS.items() if command.startswith(prefix))
    for run in range(2):
        log = tmp_path / f'{run}.log'
        with open(log, 'w') as out:
            process = subprocess.Popen(start_words(command), stdout=out,
                                       stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                       cwd=REPO, start_new_session=True)
        try:
            deadline = time.monotonic() + START_TIMEOUT_S
            while log.read_text().count(']: ready: ') < ready and process.poll() is None \
                    and time.monotonic() < deadline:
                time.sleep(0.05)
            process.send_signal(signal.SIGINT)
            status = process.wait(timeout=START_TIMEOUT_S)
        finally:  # not ended by SIGINT: its nodes must not outlive the test (nor meet the next)
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        output = log.read_text()
        assert output.count(']: ready: ') == ready, output
        assert status == 0 and 'Traceback' not in output, output
