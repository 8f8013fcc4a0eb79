"""check-bag on bags of a loaded node, whose timer skips ticks: what is lost, counted.

A node so loaded that its stream's callback runs more than a period late skips the ticks it
missed (rcl's timer stays on its grid): seen under three CPU burners on two cores, 75 Hz of
its 100 Hz, on a bag of the lift's host (none lost there) and of a far host at 20 % loss.
The session (:mod:`support.session_bag`) on such a timer (:class:`support.session_bag.
LoadedTimer`: a share of the grid instants skipped, the others late by up to a share of a
period), recorded on the node's host and by a recorder on another host under loss
(:func:`support.session_bag.network_delivery`). The bags are right: check-bag must pass them
and count every tick the stamps lack, the far bag's lost set-points as lost by the recorder,
and the node's skipped ticks as ticks with no message on any topic. Before the fix (the
stream's period taken from the median of every step, which skipped and lost ticks raise),
check-bag failed the far bags of seeds 1 and 2 (22 and 7 velocity values "differ", joint
states "where no tick can lie"). The count of the ticks lacking is "about" (the stamps' span
in periods, less the steps): within 2 % here.
"""

import re

from lift_kinematics.bags.check import check_bag
import pytest
from support.bag_records import write_records
from support.bags import _options
from support.session_bag import (
    network_delivery, NODE, session_records, skipped_ticks, TICK_NS)

# (seed, share of ticks skipped, lateness in periods) of the loaded timer: late by up to 0.9
# of a period (the far bags the median failed), and by less than half a period (where the
# stamps tell the skipped ticks closely).
HEAVY = [(1, 0.3, 0.9), (2, 0.3, 0.9)]
COUNTED = [(3, 0.25, 0.45), (7, 0.3, 0.4)]
MISSING = re.compile(r'the stamps lack about (\d+) tick\(s\) between set-points \(period '
                     r'([\d.]+) ms, .*?\): (\d+) lost by the recorder .*?, (\d+) with no '
                     r'message on any topic')


def _about(counted, lacking):
    """Whether check-bag's count of the ticks lacking is within 2 % (and 1) of ``lacking``."""
    return abs(counted - lacking) <= 1 + 0.02 * lacking


def _check(tmp_path, records):
    report = check_bag(write_records(tmp_path / 'bag', records), _options())
    text = report.text()
    assert not report.problems, text
    return text, MISSING.search(text)


@pytest.mark.parametrize('timer', HEAVY + COUNTED)
def test_loaded_node_far_bag_passes(timer, tmp_path):
    """Skipped ticks and the network's losses together: the far host's bag passes."""
    records, lost = network_delivery(session_records(timer=timer), timer[0])
    text, missing = _check(tmp_path, records)
    reference = sum(r.topic == f'{NODE}/reference' for r in lost)
    assert reference and missing, text
    if timer in COUNTED:  # every tick the stamps lack: skipped, or lost by the network
        assert _about(int(missing.group(1)), skipped_ticks(timer) + reference), text


@pytest.mark.parametrize('timer', COUNTED)
def test_loaded_node_own_bag_counts_skipped_ticks(timer, tmp_path):
    """The node's host: its bag passes, each skipped tick said, none lost by the recorder."""
    text, missing = _check(tmp_path, session_records(timer=timer))
    assert missing, text
    skipped = skipped_ticks(timer)
    assert _about(int(missing.group(1)), skipped), text
    assert abs(float(missing.group(2)) - TICK_NS * 1e-6) < 0.5, text  # ms
    # The pairing may put a value on a lost tick where it equals both (lost_ticks' count).
    assert int(missing.group(3)) <= 1, text
