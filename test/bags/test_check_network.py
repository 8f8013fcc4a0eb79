"""check-bag on a right bag recorded across a lossy network: losses counted, never failed.

The session (:mod:`support.session_bag`) as a recorder on another host gets it under loss
(:func:`support.session_bag.network_delivery`): each stream topic (``~/reference``,
``~/reference_velocity``, ``~/velocity_command``, ``~/joint_states``) is a reliable DDS
writer with a history of 10 of its own, so a lost datagram stalls that topic alone until
its repair, the messages published meanwhile then come at once, and those pushed out of the
writer's history before the repair are lost for good. Every topic keeps its order; the
topics are delayed apart, by more than the recorder's bounds of the pairing
(pairing.LATENESS, BURST) and with values logged before their set-points. The bag is right:
check-bag must pass it, count the lost set-points, and say that the velocity values were
paired by order only (the old pairing failed such bags on values that "differ" from their
set-point: seen on a far host's bag at 20 % loss, and on a loaded lift host's whose
recorder's socket overflowed).
"""

from lift_kinematics.bags.check import check_bag
import pytest
from support.bag_records import write_records
from support.bags import _options
from support.mutations import base_records, SESSION
from support.session_bag import network_delivery

# Seeds whose bags the old pairing failed (20, 52 and 36 velocity_command values "differ"),
# of the first 12; the others passed it, as they pass now.
SEEDS = (7, 10, 11)


def _summary(text, kind):
    return next(line for line in text.splitlines()
                if line.startswith(f'  /lift_kinematics/{kind}: ') and 'lost' in line)


@pytest.mark.parametrize('seed', SEEDS)
def test_bag_across_a_lossy_network_passes(seed, tmp_path):
    """Losses counted as losses, the values paired by order only, the bag passes."""
    records, lost = network_delivery(list(base_records(SESSION)), seed)
    assert lost
    report = check_bag(write_records(tmp_path / 'bag', records), _options())
    text = report.text()
    assert not report.problems, text
    assert 'paired by their order only' in _summary(text, 'velocity_command'), text
    assert 'lost: 0' not in _summary(text, 'reference'), text
