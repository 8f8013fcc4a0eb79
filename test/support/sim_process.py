"""``lift_sim_node`` as a subprocess of the tests, and its fixtures (see conftest's node helpers).

A module that uses the simulator imports ``start_sim`` (a test's simulators) or
``start_module_sim`` (simulators shared by a module's tests) from here, as a pytest plugin.
Every simulator publishes /clock and joint_states in the session's domain: run one at a time.
"""

import contextlib
from pathlib import Path
import signal
import sys

import pytest
from support.nodes import LiftNodeProcess

SIM_EXECUTABLE = Path(sys.executable).with_name('lift_sim_node')


class SimProcess(LiftNodeProcess):
    """One ``lift_sim_node`` subprocess (parameters as ``-p``, no params file)."""

    READY_SERVICE = ('std_srvs.srv', 'Trigger', 'reset')

    def __init__(self, name, params, domain_id, log_dir, extra_args=(), command_prefix=()):
        """Start the simulator ``name`` in the root namespace (see LiftNodeProcess)."""
        super().__init__(name, '', params, domain_id, log_dir, extra_args, config=None,
                         executable=SIM_EXECUTABLE, command_prefix=command_prefix)


@contextlib.contextmanager
def _simulators(probe, domain_id, log_dir):
    """Yield ``start(name, wait=True, **params)``; stop what still runs at the end.

    With ``wait``, ``start`` returns the :class:`SimProcess` once it serves ``~/reset``.
    Simulators still running at the end get SIGINT and must exit cleanly: a test that failed
    half-way must not leave its simulator publishing /clock into the next test's domain.
    """
    started = []

    def start(name, wait=True, **params):
        process = SimProcess(name, params, domain_id, log_dir)
        started.append(process)
        return process.wait_ready(probe) if wait else process

    try:
        yield start
    finally:
        running = [process for process in started if process.result is None]
        for process in running:
            process.send_signal(signal.SIGINT)
        for process in running:
            process.wait_exit().assert_clean(process.fqn)


@pytest.fixture
def start_sim(ros_probe, ros_domain_id, tmp_path_factory):
    """Return ``start(name, wait=True, **params)`` (see :func:`_simulators`); per test."""
    with _simulators(ros_probe, ros_domain_id, tmp_path_factory.mktemp('sim_nodes')) as start:
        yield start


@pytest.fixture(scope='module')
def start_module_sim(ros_probe, ros_domain_id, tmp_path_factory):
    """Return ``start(name, wait=True, **params)`` (see :func:`_simulators`); per module."""
    with _simulators(ros_probe, ros_domain_id, tmp_path_factory.mktemp('sim_nodes')) as start:
        yield start
