"""check-bag on mutated copies of right bags: each wrong one fails, each right one passes.

The mutations (:mod:`support.mutations`) change the golden bag (a real node's recording)
or the session (:mod:`support.session_bag`: a node's session made in process, every output
and the door) in one way each: values, stamps, order, duplicates, ids, announcements,
continuity, outputs, the car state, the door, a second node, metadata, truncation; and
losses, alone or in any combination (random patterns too), which must never fail a bag.
Each is written as a bag with rosbags and checked by check-bag in process.
"""

import functools

from lift_kinematics.bags.check import check_bag
import pytest
from support.bag_records import read_records, STORE, write_records
from support.bags import _options
from support.constants import GOLDEN as GOLDEN_BAG
from support.mutations import GOLDEN, loss_patterns, mutations
from support.session_bag import session_records

RANDOM_PATTERNS = 16  # random loss patterns per base
# Issue 23's items fixed so far: a mutation of another item is expected to get its verdict
# wrong still.
FIXED_ITEMS = {2, 3, 5, 6, 7, 8, 9}


@functools.lru_cache(maxsize=None)
def base_records(base):
    """Return the records of a base bag (their CDR bytes kept: a copy writes fast)."""
    if base == GOLDEN:
        return tuple(read_records(GOLDEN_BAG))
    return tuple(r if r.raw is not None else type(r)(
        r.topic, r.msgtype, r.log_ns, r.message, STORE.serialize_cdr(r.message, r.msgtype))
        for r in session_records())


def _cases(items, strict=True):
    """Return the parameters of ``items``; those of an item not fixed yet xfail.

    :param strict: whether each must fail before its fix (a random loss pattern may pass)
    """
    return [pytest.param(m, id=m.id, marks=[pytest.mark.xfail(
        strict=strict, reason=f'issue 23 item {m.item}')]
        if m.item and m.item not in FIXED_ITEMS else []) for m in items]


def _check(mutation, tmp_path):
    path = write_records(tmp_path / 'bag', mutation.change(list(base_records(mutation.base))))
    if mutation.files is not None:
        mutation.files(path)
    report = check_bag(path, _options(**mutation.options))
    return report, report.text()


@pytest.mark.parametrize('mutation', _cases(mutations()))
def test_mutation_gets_its_verdict(mutation, tmp_path):
    report, text = _check(mutation, tmp_path)
    if mutation.verdict == 'fail':
        assert report.problems, text
        assert any(mutation.problem in problem for problem in report.problems), text
    else:
        assert not report.problems, text
        assert bool(report.cut) == (mutation.verdict == 'cut'), text


@pytest.mark.parametrize('mutation', _cases(loss_patterns(RANDOM_PATTERNS), strict=False))
def test_random_losses_pass(mutation, tmp_path):
    report, text = _check(mutation, tmp_path)
    assert not report.problems, text
