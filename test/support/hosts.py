"""Hosts on one machine: private network namespaces joined by a veth pair, and faults in them.

A :class:`Network` makes two "hosts" (``ip netns``), each with its loopback up and one end of
a veth pair addressed in a test subnet of its own (``10.27.<domain>.0/24``: issue 27, the
test's domain), and a multicast route on it, so that Fast DDS discovers across it as users
configure it: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` or, separately, ``ROS_STATIC_PEERS``
(the other host's address). Every process of a host gets ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``
so that its DDS traffic is on the wire (shared memory would bypass the filters).

Faults are nftables rules inside the hosts' own namespaces only (never the machine's: a rule
there would cut the machine off): :meth:`Network.set_loss` drops a random share of the UDP
datagrams that come in over the veth (in both hosts: each direction loses that share),
:meth:`Network.partition` drops everything that comes in over it until :meth:`Network.heal`.

Teardown (:meth:`Network.close`, also from ``with``, a fixture's finalizer, or on
KeyboardInterrupt) kills the hosts' processes, deletes the namespaces (which deletes the veth
pair) and checks that ``ip netns list`` and ``ip link`` show none of them. :func:`unavailable`
says in one line why the harness cannot run here (not root, no ``ip``/``unshare``/``nft``).
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

from support.constants import REPO

# Discovery as users configure it between hosts.
DISCOVERY_MODES = ('subnet', 'static')
# The DDS ports of every domain: discovery multicast 7400 + 250 D up to user unicast ports.
DDS_PORTS = '7400-65000'
TABLE = 'lift_faults'  # the nftables table of a host's faults (inet family)
STOP_WAIT_S = 10.0  # s: how long a host's process may take to exit on SIGINT before SIGKILL
PREFIX = 'lkh'  # of every namespace and link this module makes (and looks for at teardown)


def unavailable():
    """Return why hosts cannot be made here (one line), or '' when they can."""
    if os.geteuid() != 0:
        return 'network namespaces need root (CI runs as root)'
    for tool, package in (('ip', 'iproute2'), ('unshare', 'util-linux'), ('nft', 'nftables')):
        if shutil.which(tool) is None:
            return f'no {tool} on PATH (Debian package {package})'
    probe = f'{PREFIX}probe{os.getpid()}'
    made = subprocess.run(['ip', 'netns', 'add', probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f'ip netns add failed: {made.stderr.strip()}'
    subprocess.run(['ip', 'netns', 'delete', probe], check=True)
    return ''


def _ip(*args, netns=None):
    """Run ``ip ARGS`` (inside ``netns`` if given); raise with its stderr on failure."""
    command = ['ip', *(('-n', netns) if netns else ()), *args]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f'{" ".join(command)}: {done.stderr.strip()}')


def leftovers(tag):
    """Return the namespaces and links whose names contain ``tag`` (empty: all torn down)."""
    names = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    links = subprocess.run(['ip', '-o', 'link'], capture_output=True, text=True).stdout
    return [line.split()[0] for line in names.splitlines() if tag in line] + \
        [line.split(':')[1].strip() for line in links.splitlines() if tag in line]


def goal_cuts(accepted, duration, cut_s):
    """Return the partitions of a goal accepted at ``accepted`` (s, monotonic) of ``duration``.

    One ``cut_s`` long from 1 s after the acceptance (feedback stops, then resumes), and one
    from 0.5 s before the journey's end (its result's first delivery is lost) unless the first
    already reaches that far.
    """
    mid = (accepted + 1.0, accepted + 1.0 + cut_s)
    end = (accepted + duration - 0.5, accepted + duration - 0.5 + cut_s)
    return [mid] if mid[1] >= end[0] else [mid, end]


class Host:
    """One network namespace: its name, its address, its processes."""

    def __init__(self, netns, address, env):
        """Keep the namespace ``netns`` and ``address``; ``env`` goes to every process."""
        self.netns, self.address, self.env = netns, address, env
        self.processes = []

    def command(self, args, **env):
        """Return ``args`` prefixed to run in this host with its environment (+ ``env``)."""
        settings = {**self.env, **env}
        return ['ip', 'netns', 'exec', self.netns, 'env',
                *(f'{key}={value}' for key, value in settings.items()), *map(str, args)]

    def popen(self, args, env=None, **kwargs):
        """Start ``args`` in this host (``subprocess.Popen`` keywords); it is stopped at close."""
        process = subprocess.Popen(self.command(args, **(env or {})), cwd=REPO, **kwargs)
        self.processes.append(process)
        return process

    def python(self, args, env=None, **kwargs):
        """Start ``python -m support.ARGS[0] ARGS[1:]`` from test/ in this host."""
        env = {'PYTHONPATH': str(REPO / 'test'), 'PYTHONUNBUFFERED': '1', **(env or {})}
        return self.popen([sys.executable, '-m', *args], env=env, **kwargs)

    def client(self, mode, node, *options):
        """Start ``support.net_client MODE --node NODE OPTIONS`` here; return its ClientRun."""
        return ClientRun(self.python(['support.net_client', mode, '--node', node, *map(
            str, options)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))

    def nft(self, script):
        """Run an nftables ``script`` inside this host's namespace (only there)."""
        done = subprocess.run(['ip', 'netns', 'exec', self.netns, 'nft', '-f', '-'],
                              input=script, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f'nft in {self.netns}: {done.stderr.strip()}\n{script}')

    def stop_all(self):
        """SIGINT every process still running, then SIGKILL what is left after STOP_WAIT_S.

        Processes started otherwise in the namespace (``command`` as a prefix) are SIGKILLed
        at the end: every process in it is this harness's.
        """
        for process in self.processes:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + STOP_WAIT_S
        for process in self.processes:
            try:
                process.wait(timeout=max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        pids = subprocess.run(['ip', 'netns', 'pids', self.netns], capture_output=True,
                              text=True).stdout.split()
        for pid in pids:
            try:
                os.kill(int(pid), signal.SIGKILL)
            except ProcessLookupError:
                pass


class Network:
    """Two hosts, ``lift`` and ``far``, joined by a veth pair; faults between them."""

    def __init__(self, domain_id, discovery='subnet', profile=None):
        """Make both namespaces and the link (torn down again if any step fails).

        :param profile: a Fast DDS XML profiles file every process of both hosts loads
            (``FASTRTPS_DEFAULT_PROFILES_FILE``), or None: Fast DDS's defaults
        """
        if discovery not in DISCOVERY_MODES:
            raise ValueError(f'discovery must be one of {DISCOVERY_MODES}, not {discovery!r}')
        self.tag = f'{PREFIX}{os.getpid() % 100000}'  # <= 15 characters with a suffix
        self.subnet = f'10.27.{domain_id % 256}'
        self.hosts = {}
        self.loss_percent = 0
        self.partitioned = False
        try:
            self._make(domain_id, discovery, profile)
        except BaseException:
            self.close()
            raise

    def _make(self, domain_id, discovery, profile):
        names = {'lift': (f'{self.tag}l', f'{self.subnet}.1'),
                 'far': (f'{self.tag}f', f'{self.subnet}.2')}
        for netns, _ in names.values():
            _ip('netns', 'add', netns)
            _ip('link', 'set', 'lo', 'up', netns=netns)
        (lift_ns, lift_addr), (far_ns, far_addr) = names['lift'], names['far']
        # Made in the lift's namespace, one end moved to the far one: the machine's own
        # namespace never holds either end.
        _ip('link', 'add', f'{self.tag}a', 'type', 'veth', 'peer', 'name', f'{self.tag}b',
            netns=lift_ns)
        _ip('link', 'set', f'{self.tag}b', 'netns', far_ns, netns=lift_ns)
        for (netns, address), link in ((names['lift'], f'{self.tag}a'),
                                       (names['far'], f'{self.tag}b')):
            _ip('addr', 'add', f'{address}/24', 'dev', link, netns=netns)
            _ip('link', 'set', link, 'up', netns=netns)
            _ip('route', 'add', '224.0.0.0/4', 'dev', link, netns=netns)  # DDS multicast
        for role, (netns, address) in names.items():
            peer = far_addr if role == 'lift' else lift_addr
            env = {'ROS_DOMAIN_ID': str(domain_id), 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
            if profile is not None:
                env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)
            if discovery == 'subnet':
                env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
            else:  # no multicast discovery: the peer by address, as across routed networks
                env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_STATIC_PEERS=peer)
            self.hosts[role] = Host(netns, address, env)
            # The faults' table: an input chain that only rules added later fill.
            self.hosts[role].nft(f'add table inet {TABLE}\n'
                                 f'add chain inet {TABLE} loss {{ type filter hook input '
                                 f'priority 0; policy accept; }}\n'
                                 f'add chain inet {TABLE} cut {{ type filter hook input '
                                 f'priority -10; policy accept; }}\n')

    def __getitem__(self, role):
        """Return the host ``'lift'`` or ``'far'``."""
        return self.hosts[role]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def set_loss(self, percent):
        """Drop ``percent`` % (0..100, at random) of the DDS datagrams coming in, in both hosts."""
        for host in self.hosts.values():
            rule = '' if percent == 0 else (
                f'add rule inet {TABLE} loss iifname != "lo" udp dport {DDS_PORTS} '
                f'numgen random mod 100 < {int(percent)} drop\n')
            host.nft(f'flush chain inet {TABLE} loss\n{rule}')
        self.loss_percent = percent

    def partition(self):
        """Drop everything that comes in over the veth, in both hosts, until :meth:`heal`."""
        for host in self.hosts.values():
            host.nft(f'add rule inet {TABLE} cut iifname != "lo" drop\n')
        self.partitioned = True

    def heal(self):
        """End the partition (the loss set by :meth:`set_loss` stays)."""
        for host in self.hosts.values():
            host.nft(f'flush chain inet {TABLE} cut\n')
        self.partitioned = False

    def cut_at(self, windows):
        """Partition for each ``(begin, end)`` of ``windows`` (s, time.monotonic), in order."""
        for begin, end in windows:
            time.sleep(max(begin - time.monotonic(), 0))
            self.partition()
            time.sleep(max(end - time.monotonic(), 0))
            self.heal()

    def close(self):
        """Stop every host's process, delete the namespaces; raise if any is left."""
        for host in self.hosts.values():
            host.stop_all()
        for suffix in ('l', 'f'):
            subprocess.run(['ip', 'netns', 'delete', f'{self.tag}{suffix}'],
                           capture_output=True)
        left = leftovers(self.tag)
        if left:
            raise RuntimeError(f'network namespaces or links left after teardown: {left}')


class ClientRun:
    """A :mod:`support.net_client` process: its event lines as they come, its result."""

    def __init__(self, process):
        """Read ``process``'s stdout lines in a thread (events: ``(word, rest)``)."""
        self.process, self.events, self._result = process, [], None
        self._stderr = []
        self._threads = [threading.Thread(target=self._read, daemon=True),
                         threading.Thread(target=lambda: self._stderr.extend(
                             process.stderr), daemon=True)]
        for thread in self._threads:
            thread.start()

    def _read(self):
        for line in self.process.stdout:
            word, _, rest = line.rstrip('\n').partition(' ')
            if word == 'result':
                self._result = json.loads(rest)
            else:
                self.events.append((word, rest))

    def wait_event(self, word, count=1, timeout=60.0):
        """Return the time (s, monotonic) the client gave with its ``count``-th ``word``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            found = [rest for seen, rest in self.events if seen == word]
            if len(found) >= count:
                return float(found[count - 1])
            if self.process.poll() is not None and not self._threads[0].is_alive():
                break
            time.sleep(0.01)
        raise AssertionError(f'no {word!r} #{count} from the client within {timeout} s:\n'
                             f'{self.stderr()}')

    def stderr(self):
        """Return what the client wrote to stderr so far."""
        return ''.join(self._stderr)

    def result(self, timeout=120.0):
        """Wait for the client to end (SIGINT after ``timeout`` s); return its result."""
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGINT)
            self.process.wait(timeout=STOP_WAIT_S)
        for thread in self._threads:
            thread.join(timeout=STOP_WAIT_S)
        assert self._result is not None, f'the client gave no result:\n{self.stderr()}'
        return self._result

    def stop(self):
        """SIGINT the client (a ``car``) and wait for it."""
        self.process.send_signal(signal.SIGINT)
        self.process.wait(timeout=STOP_WAIT_S)
