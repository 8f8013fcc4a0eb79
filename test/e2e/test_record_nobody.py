"""``lift-kinematics record`` of a node that does not exist: a clear error, no empty bag."""

import os
import subprocess
import sys

from support.constants import REPO

DURATION_S = 2.0  # s: the recorder's wait


def test_record_of_no_such_node_fails_after_its_wait(tmp_path):
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(tmp_path / 'bag'),
         '--duration', str(DURATION_S), '--node', '/no_such_lift'],
        capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL, cwd=REPO)
    assert result.returncode == 1, result.stdout + result.stderr
    (line,) = [line for line in result.stderr.splitlines() if line.startswith('record: error')]
    elapsed = float(line.split(' in ', 1)[1].split(' s ', 1)[0])
    assert DURATION_S <= elapsed < DURATION_S + 3.0, line  # a loaded machine lags
    assert line == (f'record: error: no message of node /no_such_lift in {elapsed:.2f} s (is '
                    'it running, named /no_such_lift, in ROS_DOMAIN_ID '
                    f'{os.environ["ROS_DOMAIN_ID"]}?): no bag written')
    assert not (tmp_path / 'bag').exists()
    assert 'Traceback' not in result.stderr
