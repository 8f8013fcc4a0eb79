"""Running ``lift_kinematics_node`` as a subprocess and talking to it with rclpy.

DDS stays on loopback and on a domain of this test session's own, set here when this module
is first imported (by conftest.py, before any test module imports rclpy; the node
subprocesses inherit both):

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``;
- ``ROS_DOMAIN_ID`` = ``$LIFT_TEST_DOMAIN_ID`` if set (for CI and tools/run_tests.sh to
  set), else ``10 + pid % 20`` (10..29), so that test runs started side by side rarely meet;
  plus 10 per pytest-xdist worker (``gw1`` adds 10), so that the workers of one run, which
  run different test files side by side, never see each other's nodes.

rclpy is imported inside the helpers only, so a run of pure-Python tests loads no ROS.
"""

import contextlib
from dataclasses import dataclass
import importlib
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from support.constants import CONFIG, REPO


def _session_domain_id():
    """Return the ROS domain of this test session (see the module docstring)."""
    configured = os.environ.get('LIFT_TEST_DOMAIN_ID')
    base = int(configured) if configured else 10 + os.getpid() % 20
    worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')  # gw0, gw1, ...
    return base + 10 * int(worker.removeprefix('gw'))


DOMAIN_ID = _session_domain_id()
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(DOMAIN_ID)


def report(capsys, text):
    """Print a measured figure past pytest's capture, marked ``[measure]``."""
    with capsys.disabled():
        print(f'\n[measure] {text}')


def spread(values_s):
    """Return 'min / median / max / std' of ``values_s`` (s) in ms."""
    ms = np.asarray(values_s) * 1e3
    return (f'min {ms.min():.2f} / median {np.median(ms):.2f} / max {ms.max():.2f} / '
            f'std {ms.std():.2f} ms')


# The node's console script, next to the interpreter running the tests (the venv's bin/).
NODE_EXECUTABLE = Path(sys.executable).with_name('lift_kinematics_node')

# Generous: the machine is shared and noisy; these bound a wait, they are never measured.
START_TIMEOUT_S = 30.0
PING_TIMEOUT_S = 2.0  # how long a client's ping waits before it is sent again (s)
CALL_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 20.0
# s: how often a wait for discovery looks again (rclpy's own waits sleep 0.25 s at a time).
MATCH_POLL_S = 0.005
# s: how long a hung node may take to write its tracebacks after SIGABRT before it is killed.
ABORT_DUMP_S = 10.0
# The parameter every test node is started with unless its test says otherwise (LiftNodeProcess).
NO_DISCOVERY_WAIT = {'discovery_wait': 0.0}


def ros_argument(value):
    """Format a Python value for ``-p name:=value`` so that rcl reads back the same type."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)  # 2.0, 1e-05, nan, inf: rcl reads all of them as doubles
    if isinstance(value, str):
        return f"'{value}'"
    return str(value)


@dataclass
class StopResult:
    """How a node process ended: exit code and everything it wrote."""

    returncode: int
    stdout: str
    stderr: str

    def assert_clean(self, what='node'):
        """Assert exit code 0 and no Python traceback or unretrieved exception on stderr."""
        assert self.returncode == 0, f'{what} exited with {self.returncode}:\n{self.stderr}'
        for marker in ('Traceback', 'never retrieved'):
            assert marker not in self.stderr, f'{what} stderr shows {marker!r}:\n{self.stderr}'


class LiftNodeProcess:
    """One ``lift_kinematics_node`` subprocess; output goes to files in ``log_dir``."""

    # The service whose discovery :meth:`wait_ready` waits for: (module, type name, ~/name).
    READY_SERVICE = ('lift_kinematics_interfaces.srv', 'PlanJourney', 'plan_journey')

    def __init__(self, name, namespace, params, domain_id, log_dir, extra_args=(),
                 config=CONFIG, executable=NODE_EXECUTABLE, command_prefix=()):
        """Start the process (does not wait for it; see :meth:`wait_ready`).

        :param name: node name (``-r __node:=``)
        :param namespace: node namespace, '' or '/...' (``-r __ns:=``)
        :param params: dict of parameter overrides (``-p``), on top of ``config`` (a params
            file, by default the config YAML) and of ``discovery_wait: 0`` (NO_DISCOVERY_WAIT:
            a test's nodes have names of their own in its domain, and the look for another of
            its name would only slow each start; a test of that look gives it a value)
        :param domain_id: ROS_DOMAIN_ID of the process
        :param extra_args: further ``--ros-args`` arguments
        :param executable: the console script to run (None ``config``: no params file)
        :param command_prefix: what runs the command, e.g. a host's ``ip netns exec NS env
            ...`` (:meth:`support.hosts.Host.command`)
        """
        self.name = name
        self.namespace = namespace.rstrip('/')
        self.fqn = f'{self.namespace}/{name}'
        args = [str(executable), '--ros-args', *(
            ('--params-file', str(config)) if config is not None else ()),
            '-r', f'__node:={name}']
        if self.namespace:
            args += ['-r', f'__ns:={self.namespace}']
        for key, value in {**NO_DISCOVERY_WAIT, **(params or {})}.items():
            args += ['-p', f'{key}:={ros_argument(value)}']
        args += list(extra_args)
        self.args = args
        # PYTHONFAULTHANDLER: a node that hangs is sent SIGABRT (wait_exit), on which Python
        # writes every thread's traceback to stderr, so the failure says where it hung.
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED='1',
                   PYTHONFAULTHANDLER='1')
        stem = (self.namespace.strip('/').replace('/', '_') + '_' + name).lstrip('_')
        self._stdout_path = Path(log_dir) / f'{stem}.stdout'
        self._stderr_path = Path(log_dir) / f'{stem}.stderr'
        with open(self._stdout_path, 'w') as out, open(self._stderr_path, 'w') as err:
            self.process = subprocess.Popen([*command_prefix, *args], stdout=out, stderr=err,
                                            env=env, cwd=REPO)
        self.result = None

    def topic(self, suffix):
        """Return the absolute name of the node's private ``~/suffix``."""
        return f'{self.fqn}/{suffix}'

    def stderr(self):
        """Return what the process wrote to stderr so far."""
        return self._stderr_path.read_text()

    def wait_ready(self, probe, timeout=START_TIMEOUT_S):
        """Wait until READY_SERVICE answers discovery; fail if the process dies first."""
        module, type_name, service = self.READY_SERVICE
        srv_type = getattr(importlib.import_module(module), type_name)
        client = probe.node.create_client(srv_type, self.topic(service))
        deadline = time.monotonic() + timeout
        try:
            while not client.service_is_ready():  # not wait_for_service: it sleeps 0.25 s
                time.sleep(MATCH_POLL_S)
                if self.process.poll() is not None:
                    pytest.fail(f'{self.fqn} exited with {self.process.returncode} before '
                                f'serving:\n{self.stderr()}')
                if time.monotonic() > deadline:
                    pytest.fail(f'{self.fqn} did not serve {service} within {timeout} s:\n'
                                f'{self.stderr()}')
        finally:
            probe.node.destroy_client(client)
        return self

    def wait_exit(self, timeout=STOP_TIMEOUT_S):
        """Wait for the process to end by itself; return a :class:`StopResult`."""
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGABRT)  # the threads' tracebacks, then the end
            try:
                self.process.wait(timeout=ABORT_DUMP_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
            pytest.fail(f'{self.fqn} did not exit within {timeout} s; its stderr, with the '
                        f"threads' tracebacks at SIGABRT:\n{self.stderr()}")
        self.result = StopResult(self.process.returncode, self._stdout_path.read_text(),
                                 self.stderr())
        return self.result

    def send_signal(self, sig=signal.SIGINT):
        """Send ``sig`` if the process still runs (see :meth:`wait_exit`)."""
        if self.process.poll() is None:
            self.process.send_signal(sig)

    def stop(self, sig=signal.SIGINT, timeout=STOP_TIMEOUT_S):
        """Send ``sig`` and wait for the exit; return a :class:`StopResult` (no checks)."""
        self.send_signal(sig)
        return self.wait_exit(timeout)


class Inbox:
    """Messages a subscription received, each with its receipt time (time.monotonic, s)."""

    def __init__(self, node):
        """Start empty; :meth:`RosProbe.subscribe` attaches the subscription of ``node``."""
        self.messages = []
        self.received = []
        self.infos = []  # message info dicts, if subscribed with_info
        self.subscription = None
        self._node = node

    def close(self):
        """Destroy the subscription (keeps the messages); a probe spins faster with fewer."""
        if self.subscription is not None:
            self._node.destroy_subscription(self.subscription)
            self.subscription = None

    def __call__(self, message):
        """Record ``message`` (subscription callback)."""
        self.received.append(time.monotonic())
        self.messages.append(message)

    def with_info(self, message, info):
        """Record ``message`` and its message info (subscription callback with info)."""
        self.infos.append(info)
        self(message)

    def __len__(self):
        """Return the number of messages so far."""
        return len(self.messages)


class RosProbe:
    """An rclpy node in the test process; its helpers spin it until they have their answer."""

    def __init__(self, context, name):
        """Create node ``name`` in ``context`` with a single-threaded executor."""
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = context
        self.node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def destroy(self):
        """Destroy the node and the executor."""
        self.executor.shutdown()
        self.node.destroy_node()

    def spin_for(self, seconds):
        """Process callbacks for ``seconds`` (s)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.01, max(deadline - time.monotonic(), 0)))

    def spin_until(self, predicate, timeout=START_TIMEOUT_S):
        """Process callbacks until ``predicate()`` is true; return it (False on timeout)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return predicate()
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def client(self, srv_type, name, timeout=START_TIMEOUT_S, ping=None):
        """Return a client of service ``name``, once the service is discovered.

        Keep-all history: with Fast DDS every response of a service reaches every client of
        it, so the default keep-last-10 can push this client's own answer out while other
        clients (or an abandoned big call) are being answered (see test/load_clients.py).

        Discovery is polled while spinning (rclpy's ``wait_for_service`` sleeps 0.25 s at
        a time). It says only that this client found the server: an answer the server
        sends before it has matched this client's reader is dropped (the node logs
        "failed to send response (timeout)"; seen on a test's first call, a journey start).
        With ``ping`` (a request that changes nothing) the client sends it, again each
        PING_TIMEOUT_S, until it is answered: from then on the server has this client.
        """
        from rclpy.qos import HistoryPolicy, qos_profile_services_default, QoSProfile
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                         reliability=qos_profile_services_default.reliability,
                         durability=qos_profile_services_default.durability)
        client = self.node.create_client(srv_type, name, qos_profile=qos)
        assert self.spin_until(client.service_is_ready, timeout), f'no service {name}'
        deadline = time.monotonic() + timeout
        while ping is not None:
            future = client.call_async(ping)
            if self.spin_until(future.done, PING_TIMEOUT_S):
                break
            client.remove_pending_request(future)
            assert time.monotonic() < deadline, f'no answer from {name} within {timeout} s'
        return client

    def plan_client(self, name, timeout=START_TIMEOUT_S):
        """Return a ``~/plan_journey`` client, pinged with a plan-only request (d = 0)."""
        from lift_kinematics_interfaces.srv import PlanJourney
        return self.client(PlanJourney, name, timeout, ping=PlanJourney.Request(distance=0.0))

    def call(self, client, request, timeout=CALL_TIMEOUT_S):
        """Call ``client`` with ``request`` and return the response (fails on timeout)."""
        # Not executor.spin_until_future_complete: with a timeout, rclpy 7.1 (Jazzy) spins
        # about 150 times per call here, which took a 1,000-sample call from ~2.5 to ~15 ms.
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                client.remove_pending_request(future)
                pytest.fail(f'no answer from {client.srv_name} within {timeout} s')
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def subscribe(self, msg_type, topic, qos, with_info=False):
        """Subscribe to ``topic``; return the :class:`Inbox` that collects its messages.

        With ``with_info`` the inbox also keeps each message's info (``infos``: dicts with
        ``publication_sequence_number``, ``source_timestamp``, ...).
        """
        inbox = Inbox(self.node)
        callback = inbox.with_info if with_info else inbox
        inbox.subscription = self.node.create_subscription(msg_type, topic, callback, qos)
        return inbox

    def wait_for_publisher(self, inbox, count=1, timeout=START_TIMEOUT_S):
        """Spin until ``inbox`` holds ``count`` messages; fail after ``timeout`` s."""
        if not self.spin_until(lambda: len(inbox) >= count, timeout):
            pytest.fail(f'{inbox.subscription.topic_name}: {len(inbox)} of {count} messages '
                        f'within {timeout} s')

    def set_parameters(self, node_fqn, **values):
        """Set parameters of node ``node_fqn`` one by one; return the SetParametersResults."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        client = self._parameter_client(SetParameters, node_fqn, 'set_parameters')
        request = SetParameters.Request(parameters=[
            Parameter(name, value=value).to_parameter_msg() for name, value in values.items()])
        return self.call(client, request).results

    def get_parameters(self, node_fqn, *names):
        """Return ``{name: value}`` of parameters of node ``node_fqn``."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        client = self._parameter_client(GetParameters, node_fqn, 'get_parameters')
        values = self.call(client, GetParameters.Request(names=list(names))).values
        return {name: parameter_value_to_python(value) for name, value in zip(names, values)}

    def _parameter_client(self, srv_type, node_fqn, service):
        """Return a (cached) client of the node's parameter service."""
        key = (node_fqn, service)
        cache = self.__dict__.setdefault('_parameter_clients', {})
        if key not in cache:
            cache[key] = self.client(srv_type, f'{node_fqn}/{service}')
        return cache[key]


@contextlib.contextmanager
def probe_on_domain(domain_id, name):
    """Yield a :class:`RosProbe` in a context of its own on ``domain_id``."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    probe = RosProbe(context, name)
    try:
        yield probe
    finally:
        probe.destroy()
        context.try_shutdown()
