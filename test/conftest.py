"""Fixtures of the test suite (helpers in support/: no test file imports another).

DDS stays on loopback and on a domain of this session's own: importing support.nodes sets
``ROS_AUTOMATIC_DISCOVERY_RANGE`` and ``ROS_DOMAIN_ID`` before any test module imports rclpy
(see its docstring). rclpy is imported inside the fixtures only, so a run of pure-Python
tests loads no ROS.

Fixtures (see each docstring):

- ``ros_domain_id``: the domain of this session;
- ``rclpy_context``: an initialised rclpy Context of the test process (session);
- ``ros_probe``: a :class:`~support.nodes.RosProbe`, an rclpy node in the test process with
  blocking helpers (service calls, subscriptions, parameters), spun only while a helper
  waits (module);
- ``start_lift_node``: starts nodes as subprocesses (name, namespace, parameters, domain) and
  waits until each serves ``~/plan_journey`` (on another domain, with a probe of its own
  there); at the end of the module every node still running is stopped with SIGINT, which
  must give exit code 0 and no traceback.
"""

import os
import signal

import pytest

# The helper modules: pytest rewrites their asserts too (as in test files) only if told
# before their first import.
pytest.register_assert_rewrite('support')

from support.constants import CONFIG, NO_FLOORS_VALUES  # noqa: E402 (after the rewrite hook)
from support.nodes import DOMAIN_ID, LiftNodeProcess, probe_on_domain, RosProbe  # noqa: E402
import yaml  # noqa: E402


def pytest_configure(config):
    """Let the processes the tests start take SIGINT, even if this one was started ignoring it.

    A shell without job control starts a background job (``cmd &``, ``nohup``) with SIGINT
    ignored, and every process started from it inherits that: the tests stop their nodes and
    scripts with SIGINT (as Ctrl-C would), and a script that ignores it would run on.
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope='session')
def ros_domain_id():
    """Return the ROS_DOMAIN_ID of this session (every node started here uses it by default)."""
    return DOMAIN_ID


@pytest.fixture(scope='session')
def rclpy_context():
    """Yield an initialised rclpy Context for the test process (no rclpy signal handlers)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID,
               signal_handler_options=SignalHandlerOptions.NO)
    yield context
    context.try_shutdown()


@pytest.fixture(scope='module')
def ros_probe(rclpy_context, request):
    """Yield a :class:`RosProbe` for this test module, its node name unique to the module."""
    name = f'probe_{os.getpid()}_{request.module.__name__.replace(".", "_")}'
    probe = RosProbe(rclpy_context, name)
    yield probe
    probe.destroy()


@pytest.fixture(scope='module')
def start_lift_node(ros_probe, tmp_path_factory):
    """Return ``start(name, namespace='', params=None, ..., wait=True, floors=True)``.

    ``start`` launches ``lift_kinematics_node`` with config/lift_kinematics.yaml (with
    ``floors=False``, the same values but no floors) plus the given overrides and (with
    ``wait``) returns a :class:`LiftNodeProcess` once it serves
    ``~/plan_journey``. Nodes still running when the module ends get SIGINT and must exit
    with 0 and no traceback; a test may stop one earlier with ``process.stop(sig)``.
    """
    log_dir = tmp_path_factory.mktemp('lift_nodes')
    no_floors = log_dir / 'no_floors.yaml'
    no_floors.write_text(yaml.safe_dump({'/**': {'ros__parameters': NO_FLOORS_VALUES}}))
    started = []

    def start(name, namespace='', params=None, domain_id=None, extra_args=(), wait=True,
              floors=True):
        domain_id = DOMAIN_ID if domain_id is None else domain_id
        process = LiftNodeProcess(name, namespace, params, domain_id, log_dir, extra_args,
                                  CONFIG if floors else no_floors)
        started.append(process)
        if wait and domain_id == DOMAIN_ID:
            process.wait_ready(ros_probe)
        elif wait:  # the probe cannot see another domain: wait with one of its own there
            with probe_on_domain(domain_id, f'{ros_probe.node.get_name()}_d{domain_id}') \
                    as probe:
                process.wait_ready(probe)
        return process

    yield start
    running = [process for process in started if process.result is None]
    for process in running:  # all at once: they shut down in parallel
        process.send_signal(signal.SIGINT)
    for process in running:
        process.wait_exit().assert_clean(process.fqn)
