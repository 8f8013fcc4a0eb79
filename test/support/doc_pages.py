"""The README's and docs/'s pages, their fenced blocks and shell commands, for test_readme*.py.

Each page (README.md and docs/*.md) by its path from the repo root; each shell block's
commands, and how the docs tests run each (:func:`how_run`): started as a node, by the ros2
CLI's stand-in (``ros2_cli``), as the CLI, as a transcript, or not run (NOT_RUN says why).
"""

import re

from support.constants import REPO

PAGES = {path.relative_to(REPO).as_posix(): path.read_text()
         for path in [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]}
README = PAGES['README.md']
# A fenced block that is a terminal transcript: '$ lift-kinematics ...', then its output.
TRANSCRIPT_PREFIX = '$ lift-kinematics '
# Commands that start nodes: the command's first words, and how many ready lines it says.
STARTS = {'tools/run_node.sh': 1, 'tools/run_sim.sh': 2, 'lift_kinematics_node': 1,
          'ros2 run lift_kinematics': 1}
# Commands the ros2 CLI stand-in runs (support/ros2_cli.py).
ROS2_VERBS = ('ros2 service call ', 'ros2 action send_goal ', 'ros2 topic pub ',
              'ros2 topic echo ', 'ros2 param set ')
# What is not run, by the command's first words, and why.
NOT_RUN = {
    'tools/run_tests.sh': 'the whole suite: .ci/run runs it',
    'lift-kinematics record ': 'records for 20 or 30 s of journeys: test/e2e/test_bag.py and '
                               'test_sim_launch.py record and check bags so',
    'lift-kinematics check-bag ': 'the bag of the record before it',
    'lift-kinematics reindex ': 'the bag of a recorder killed',
    'lift-kinematics ride-quality ': 'the bag of a recorded run: test/e2e/'
                                     'test_ride_quality_sim.py records one and reports it',
    'wait': 'for the record before it',
    'ros2 bag record ': 'rosbag2 is not on PyPI (lift-kinematics record is)',
    'ros2 launch ': 'no ros2 launch on PyPI: tools/run_sim.sh starts what sim.launch.py does '
                    '(test/sim/test_files.py)',
    'ros2 security ': 'SROS2 needs Fast DDS security plugins, which the PyPI build lacks '
                      '(docs/security.md; test/e2e/test_permissions.py checks the policy)',
    'ros2 run robot_state_publisher ': 'ros2_control and its nodes are not on PyPI',
    'ros2 run controller_manager ': 'ros2_control is not on PyPI',
    'ros2 control ': 'ros2_control is not on PyPI',
}


def fenced(text):
    """Return ``[(language, block)]`` of a page's fenced blocks, in order ('' for untagged)."""
    return re.findall(r'^```(\w*)\n(.*?)^```\n', text, flags=re.S | re.M)


def code_blocks(language):
    """Return every fenced code block of ``language`` ('' for untagged) of every page."""
    return [block for text in PAGES.values() for tag, block in fenced(text) if tag == language]


def command_lines(block):
    """Return a shell block's commands: continued lines joined, comments cut."""
    joined = re.sub(r'\\\n\s*', ' ', block)
    return [command for command in (re.split(r'\s+#|^#', line)[0].strip()
                                    for line in joined.splitlines()) if command]


def how_run(command):
    """Return how ``command`` is run: 'start', 'ros2', 'cli', 'transcript' or 'not run'."""
    if command.startswith(TRANSCRIPT_PREFIX):
        return 'transcript'
    if any(command.startswith(prefix) for prefix in NOT_RUN):
        return 'not run'
    if any(command.startswith(prefix) for prefix in STARTS):
        return 'start'
    if command.startswith(ROS2_VERBS):
        return 'ros2'
    if command.startswith('lift-kinematics '):
        return 'cli'
    return 'unknown'


SHELL_BLOCKS = [block for block in code_blocks('') if not block.startswith(TRANSCRIPT_PREFIX)]
COMMANDS = [command for block in SHELL_BLOCKS for command in command_lines(block)]
