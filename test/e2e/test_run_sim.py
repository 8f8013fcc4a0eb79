"""tools/run_sim.sh: the simulator and the lift node following it, without ``ros2 launch``.

It is run as a person runs it (its own process, the test's domain): both nodes come up, a
goal from G to floor 2 succeeds with the measured car level, and SIGINT or SIGTERM to the
script stops both, cleanly; a lift node that refuses to start stops the simulator too. That
it starts what launch/sim.launch.py starts is test/sim/test_files.py's check (``--print``).
"""

import importlib
import os
import signal
import subprocess
import time

from support.car_client import go_when_ready
from support.constants import CONFIG_VALUES as CONFIG, REPO
from support.nodes import LiftNodeProcess, START_TIMEOUT_S, STOP_TIMEOUT_S
from support.sim_process import SimProcess
import pytest

RUN_SIM = REPO / 'tools' / 'run_sim.sh'
RESULT_TIMEOUT_S = 60.0  # wall s: bounds the wait, never measured


class RunSim:
    """``tools/run_sim.sh`` as a subprocess, its output in a file, its two nodes' processes."""

    def __init__(self, log_dir, *arguments):
        """Start it (does not wait)."""
        self._log = log_dir / 'run_sim.log'
        with open(self._log, 'w') as out:
            self.process = subprocess.Popen([RUN_SIM, *arguments], stdout=out,
                                            stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, cwd=REPO)

    def output(self):
        """Return what it and its nodes wrote so far."""
        return self._log.read_text()

    def children(self):
        """Return the pids of its two nodes, once it runs them (after its set-up check)."""
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            done = subprocess.run(['pgrep', '-P', str(self.process.pid)], capture_output=True,
                                  text=True)
            pids = [int(pid) for pid in done.stdout.split()]
            if len(pids) == 2:
                return pids
            time.sleep(0.01)
        pytest.fail(f'run_sim.sh started {pids}, not two nodes:\n{self.output()}')

    def wait_ready(self, probe):
        """Wait until the simulator serves ~/reset and the lift node ~/plan_journey."""
        for process, fqn in ((SimProcess, '/lift_sim'), (LiftNodeProcess, '/lift_kinematics')):
            module, type_name, service = process.READY_SERVICE
            srv_type = getattr(importlib.import_module(module), type_name)
            client = probe.node.create_client(srv_type, f'{fqn}/{service}')
            try:
                ready = probe.spin_until(lambda: client.service_is_ready()
                                         or self.process.poll() is not None, START_TIMEOUT_S)
                assert ready and self.process.poll() is None, self.output()
            finally:
                probe.node.destroy_client(client)

    def stop(self, sig):
        """Send ``sig`` to the script; return its exit status once it and its nodes ended."""
        nodes = self.children()
        self.process.send_signal(sig)
        return self.wait_exit(nodes)

    def wait_exit(self, nodes):
        """Return the script's exit status once it has ended; its ``nodes`` must be gone."""
        try:
            status = self.process.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            for pid in [*nodes, self.process.pid]:
                os.kill(pid, signal.SIGKILL)
            self.process.wait()
            pytest.fail(f'run_sim.sh did not end within {STOP_TIMEOUT_S} s:\n{self.output()}')
        assert not [pid for pid in nodes if os.path.exists(f'/proc/{pid}')], self.output()
        return status


@pytest.fixture
def run_sim(tmp_path):
    """Return ``start(*arguments)``: a :class:`RunSim`; one still running is killed at the end."""
    started = []

    def start(*arguments):
        started.append(RunSim(tmp_path, *arguments))
        return started[-1]

    yield start
    for script in started:
        if script.process.poll() is None:
            script.stop(signal.SIGTERM)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=lambda sig: sig.name)
def test_run_sim_drives_the_car_to_a_floor_and_stops_both(ros_probe, run_sim, sig):
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    script = run_sim('--lockstep')
    script.wait_ready(ros_probe)
    action = ActionClient(ros_probe.node, GoToFloor, '/lift_kinematics/go_to_floor')
    try:
        assert action.wait_for_server(timeout_sec=START_TIMEOUT_S)
        result = go_when_ready(ros_probe, action, '2', RESULT_TIMEOUT_S)
    finally:
        action.destroy()
    assert result.success, (result.message, script.output())
    height = CONFIG['floor_heights'][CONFIG['floor_names'].index('2')]
    assert abs(result.measured_position - height) <= CONFIG['levelling_tolerance']
    assert script.stop(sig) == 0, script.output()
    assert 'Traceback' not in script.output()


def test_a_lift_node_that_refuses_to_start_stops_the_simulator(run_sim):
    script = run_sim('--', '-p', 'max_velocity:=fast')
    status = script.wait_exit(script.children())
    assert status == 1, script.output()
    assert "[lift_kinematics]: max_velocity must be a double (m/s): -p max_velocity:=fast " \
        "gives the string 'fast'" in script.output()
    assert 'Traceback' not in script.output()
