"""check-bag on a right bag recorded across a lossy network: losses counted, never failed.

The session (:mod:`support.session_bag`) as a recorder on another host gets it under loss
(:func:`network_delivery`): each stream topic (``~/reference``, ``~/reference_velocity``,
``~/velocity_command``, ``~/joint_states``) is a reliable DDS writer with a history of 10 of
its own, so a lost datagram stalls that topic alone until its repair, the messages published
meanwhile then come at once, and those pushed out of the writer's history before the repair
are lost for good. Every topic keeps its order; the topics are delayed apart, by more than
the recorder's bounds of the pairing (pairing.LATENESS, BURST) and with values logged before
their set-points. The bag is right: check-bag must pass it, count the lost set-points, and
say that the velocity values were paired by order only (the old pairing failed such bags on
values that "differ" from their set-point: seen on a far host's bag at 20 % loss, and on a
loaded lift host's whose recorder's socket overflowed).
"""

import random

from lift_kinematics.bags.check import check_bag
import pytest
from support.bag_records import write_records
from support.bags import _options
from support.mutations import base_records, kind_of, SESSION

STREAMS = ('reference', 'reference_velocity', 'velocity_command', 'joint_states')
HISTORY = 10  # the node's writer history of each stream (REFERENCE_QOS)
LOSS = 0.04  # share of a topic's messages whose datagram is lost
# s: how long a repair takes (uniform): the 25 Hz session's history holds 0.4 s, so the
# longer repairs lose messages for good, and the gaps they leave stay shorter than check-bag's
# --max-gap (0.5 s beyond the period; a longer one fails as a gap, "set-points missing").
REPAIR_S = (0.3, 0.85)
# Seeds whose bags the old pairing failed (20, 52 and 36 velocity_command values "differ"),
# of the first 12; the others passed it, as they pass now.
SEEDS = (7, 10, 11)


def network_delivery(records, seed):
    """Return ``records`` as a recorder across a lossy network logs them (module docstring)."""
    rng = random.Random(seed)
    out, lost = [], []
    for kind in STREAMS:
        indices = [i for i, record in enumerate(records) if kind_of(record) == kind]
        stall_end, queued = -1, []
        for i in indices:
            record = records[i]
            if record.log_ns >= stall_end:
                out += [records[j].at(stall_end) for j in queued[-HISTORY:]]
                lost += queued[:-HISTORY]
                queued = []
                if rng.random() < LOSS:  # this datagram is lost: the topic stalls
                    stall_end = record.log_ns + round(rng.uniform(*REPAIR_S) * 1e9)
                    queued.append(i)
                    continue
                out.append(record)
            else:
                queued.append(i)
        out += [records[j].at(stall_end) for j in queued[-HISTORY:]]
        lost += queued[:-HISTORY]
    taken = {id(r) for r in out}
    rest = [r for r in records if kind_of(r) not in STREAMS]
    assert not taken & {id(r) for r in rest}
    return sorted(out + rest, key=lambda r: r.log_ns), len(lost)


def _summary(text, kind):
    return next(line for line in text.splitlines()
                if line.startswith(f'  /lift_kinematics/{kind}: ') and 'lost' in line)


@pytest.mark.parametrize('seed', SEEDS)
def test_bag_across_a_lossy_network_passes(seed, tmp_path):
    """Losses counted as losses, the values paired by order only, the bag passes."""
    records, lost = network_delivery(list(base_records(SESSION)), seed)
    assert lost > 0
    report = check_bag(write_records(tmp_path / 'bag', records), _options())
    text = report.text()
    assert not report.problems, text
    assert 'paired by their order only' in _summary(text, 'velocity_command'), text
    assert 'lost: 0' not in _summary(text, 'reference'), text
