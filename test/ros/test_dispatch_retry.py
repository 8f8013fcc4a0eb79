"""examples/dispatch_hall_call.py's sends follow docs/node.md's retry rule (no node started).

``by_the_rule`` is driven with fake clients and futures: which send makes a new client, how
many sends it makes, and which answer it takes (the first answered, whichever send it
answers, as a late repair of an earlier send does).
"""

import importlib.util

import pytest
from support.constants import REPO

EXAMPLE = REPO / 'examples' / 'dispatch_hall_call.py'


@pytest.fixture
def example(monkeypatch):
    spec = importlib.util.spec_from_file_location('dispatch_hall_call', EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, 'RETRY_TIMEOUT_S', 0.02)  # s: the rule's 3 s, shortened
    return module


class Future:
    """A request's future: done once answered."""

    def __init__(self):
        self.answered = False

    def done(self):
        return self.answered


class Network:
    """Clients and sends as the rule makes them; ``answers[k]``: the send answered at send k."""

    def __init__(self, answers):
        self.answers, self.clients, self.sends = answers, [], []

    def new_client(self):
        self.clients.append(len(self.sends))  # the send it is made for
        return len(self.clients) - 1

    def send(self, client):
        future = Future()
        self.sends.append((client, future))
        answered = self.answers.get(len(self.sends) - 1)
        if answered is not None:
            self.sends[answered][1].answered = True
        return future


class Executor:
    def spin_once(self, timeout_sec):
        pass


def test_the_first_send_answered_takes_one_client(example):
    network = Network({0: 0})
    index, future = example.by_the_rule(Executor(), network.new_client, network.send, 6)
    assert (index, future) == (0, network.sends[0][1])
    assert network.clients == [0] and len(network.sends) == 1


def test_a_late_answer_to_an_earlier_send_is_taken(example):
    # No answer to sends 0-2; with send 3 (from the second client) send 1's answer comes.
    network = Network({3: 1})
    index, future = example.by_the_rule(Executor(), network.new_client, network.send, 6)
    assert (index, future) == (1, network.sends[1][1])
    assert network.clients == [0, 2]  # every second send from a new client
    assert [client for client, _ in network.sends] == [0, 0, 1, 1]


def test_no_answer_in_the_sends_allowed(example):
    network = Network({})
    assert example.by_the_rule(Executor(), network.new_client, network.send, 6) == (None, None)
    assert network.clients == [0, 2, 4] and len(network.sends) == 6
    network = Network({})
    assert example.by_the_rule(Executor(), network.new_client, network.send, 16) == (None, None)
    assert network.clients == list(range(0, 16, 2)) and len(network.sends) == 16


@pytest.mark.parametrize('tries', ['0', '-1'])
def test_tries_below_one_is_refused(example, tries, capsys):
    with pytest.raises(SystemExit) as stopped:
        example.main(['7', '/lift_1/lift_kinematics', '--tries', tries])
    assert stopped.value.code == 2
    assert f'--tries must be at least 1, got {tries}' in capsys.readouterr().err
