"""check-bag's account per topic: messages checked exactly, within bounds, not checked; lost.

On the session (:mod:`support.session_bag`, every topic of a node) as recorded, and with
known messages lost: each count must be what the bag holds and what was taken from it.
"""

import re

from lift_kinematics.bags.check import check_bag
import pytest
from support.bags import _options
from support.mutations import base_records, drop, middle_moving, Mutation, of_kind, SESSION

LINE = re.compile(r'  (?P<topic>\S+): (?P<exact>\d+) checked exactly(?:, (?P<bounded>\d+) '
                  r'within bounds \([^)]*\))?(?:, (?P<unchecked>\d+) not checked \([^)]*\))?; '
                  r'lost: (?P<lost>\d+|cannot be counted)')


def _account(change, tmp_path):
    """Return {kind: (exact, bounded, unchecked, lost)} of check-bag's account of a change."""
    report = check_bag(Mutation('account', 'losses', SESSION, change, 'pass').write(
        tmp_path / 'bag'), _options())
    assert not report.problems, report.text()
    lines = report.text().split('per topic: ', 1)[1].splitlines()[1:]
    found = {}
    for line in lines:
        match = LINE.match(line)
        if match:
            lost = match['lost']
            found[match['topic'].rsplit('/', 1)[1]] = (
                int(match['exact']), int(match['bounded'] or 0), int(match['unchecked'] or 0),
                None if lost == 'cannot be counted' else int(lost))
    return found


def _spread(records, kind, count):
    """Return ``count`` indices of ``kind`` records of moving set-points, 20 set-points apart."""
    points = of_kind(records, 'reference')
    first = points.index(middle_moving(records, 0.2))
    return [of_kind(records, kind)[first + 20 * k] for k in range(count)]


@pytest.fixture(scope='module')
def session():
    return list(base_records(SESSION))


def test_every_message_of_the_session_is_accounted_for(session, tmp_path):
    found = _account(lambda r: r, tmp_path)
    for kind in ('reference', 'joint_states', 'journey', 'joint_trajectory'):
        assert found[kind] == (len(of_kind(session, kind)), 0, 0, 0), (kind, found)
    for kind in ('reference_velocity', 'velocity_command'):
        exact, bounded, unchecked, lost = found[kind]
        assert (exact + bounded, unchecked, lost) == (len(of_kind(session, kind)), 0, 0), found
    exact, bounded, unchecked, lost = found['car_state']
    assert (exact + bounded, unchecked, lost) == (len(of_kind(session, 'car_state')), 0, None)


@pytest.mark.parametrize('kind, shows', [('reference', 'reference'),
                                         ('reference_velocity', 'reference_velocity'),
                                         ('velocity_command', 'velocity_command'),
                                         ('joint_states', 'joint_states')])
def test_lost_messages_are_counted_on_their_topic(session, tmp_path, kind, shows):
    """Three messages of ``kind`` lost while the car moves: the account of ``shows`` says 3.

    A lost set-point shows as a tick whose value and joint state the bag holds without it.
    """
    found = _account(lambda r: drop(r, _spread(r, kind, 3)), tmp_path)
    assert found[shows][3] == 3, found
    for other in ('reference', 'reference_velocity', 'velocity_command', 'joint_states'):
        if other != shows:
            assert found[other][3] == 0, (other, found)
