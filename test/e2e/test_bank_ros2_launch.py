"""launch/bank.launch.py under the real ``ros2 launch``, and with rviz2, where they exist.

There is no ros2 CLI, no ros2launch and no rviz2 on PyPI (docs: ros-from-pypi): here both
tests are skipped, each saying why in one line; on a machine with a full ROS 2 install they
run the launch file as users do. test/sim/test_bank_launch.py checks what it launches
without the launch packages, test/e2e/test_bank_dispatch.py two of its lifts for real.
"""

import os
import re
import shutil
import signal
import subprocess
import threading
import time

import pytest
from support.nodes import DOMAIN_ID

READY_S = 90.0  # s: the lifts' nodes may take that long to say they are ready
STOP_S = 30.0  # s: ros2 launch may take that long to end its processes on SIGINT
RVIZ_S = 60.0  # s: rviz2 (offscreen) may take that long to subscribe to the lift's markers
MARKERS = '/lift_1/lift_kinematics/markers'


def _missing(executable, what):
    """Return why ``what`` cannot run here (one line), or ''."""
    if shutil.which(executable) is None:
        return (f'no {executable} on PATH: {what} needs a full ROS 2 install (not on PyPI); '
                'test/sim/test_bank_launch.py checks the launch description without it')
    return ''


class Launch:
    """``ros2 launch lift_kinematics bank.launch.py ARGS`` with its output read in a thread."""

    def __init__(self, *arguments):
        env = {**os.environ, 'ROS_DOMAIN_ID': str(DOMAIN_ID), 'QT_QPA_PLATFORM': 'offscreen'}
        self.process = subprocess.Popen(
            ['ros2', 'launch', 'lift_kinematics', 'bank.launch.py', *arguments], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True)
        self.lines = []
        self._reader = threading.Thread(target=lambda: self.lines.extend(self.process.stdout),
                                        daemon=True)
        self._reader.start()

    def wait_for(self, predicate, timeout_s):
        """Wait until ``predicate(lines)`` holds (asserted), or the launch ends."""
        deadline = time.monotonic() + timeout_s
        while not predicate(list(self.lines)) and time.monotonic() < deadline \
                and self.process.poll() is None:
            time.sleep(0.1)
        assert predicate(list(self.lines)), ''.join(self.lines[-40:])

    def stop(self):
        """SIGINT the launch; return its exit code (SIGKILL after STOP_S: then asserted)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(timeout=STOP_S)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()
            raise AssertionError('ros2 launch did not end on SIGINT:\n' + ''.join(self.lines))


def _ready(lifts):
    """Return a predicate: every lift's node has logged its ready line."""
    def predicate(lines):
        said = {m.group(1) for line in lines
                for m in [re.search(r'ready: /(lift_\d+)/lift_kinematics/plan_journey', line)]
                if m}
        return said == {f'lift_{i}' for i in range(1, lifts + 1)}
    return predicate


def test_bank_under_ros2_launch():
    """lifts:=2: both nodes ready in their namespaces; SIGINT ends the launch cleanly."""
    reason = _missing('ros2', 'ros2 launch')
    if reason:
        pytest.skip(reason)
    launch = Launch('lifts:=2')
    try:
        launch.wait_for(_ready(2), READY_S)
    finally:
        code = launch.stop()
    text = ''.join(launch.lines)
    assert code == 0, text
    assert 'Traceback' not in text and 'process has died' not in text, text


def _subscribers(topic):
    """Return the subscription count ``ros2 topic info`` says of ``topic`` (0 if none)."""
    done = subprocess.run(['ros2', 'topic', 'info', topic], capture_output=True, text=True,
                          env={**os.environ, 'ROS_DOMAIN_ID': str(DOMAIN_ID)}, timeout=30)
    found = re.search(r'Subscription count: (\d+)', done.stdout)
    return int(found.group(1)) if found else 0


def test_bank_with_rviz2_under_ros2_launch():
    """rviz:=true: rviz2 (offscreen) starts on the bank's config and shows the lift's markers.

    Shown: something subscribes to the lift's ``~/markers`` (rviz2's bank display: the launch
    starts nothing else that does); the launch ends cleanly on SIGINT with rviz2 in it.
    """
    reason = _missing('ros2', 'ros2 launch') or _missing('rviz2', 'rviz2')
    if reason:
        pytest.skip(reason)
    launch = Launch('lifts:=1', 'rviz:=true')
    try:
        launch.wait_for(_ready(1), READY_S)
        deadline = time.monotonic() + RVIZ_S
        while _subscribers(MARKERS) < 1 and time.monotonic() < deadline:
            time.sleep(0.5)
        assert _subscribers(MARKERS) >= 1, ''.join(launch.lines)
    finally:
        code = launch.stop()
    text = ''.join(launch.lines)
    assert code == 0 and 'process has died' not in text, text
