"""check-bag on mutated copies of right bags: each wrong one fails, each right one passes.

The mutations (:mod:`support.mutations`) change the golden bag (a real node's recording)
or the session (:mod:`support.session_bag`: a node's session made in process, every output
and the door) in one way each: values, stamps, order, duplicates, ids, announcements,
continuity, outputs, the car state, the door, a second node, metadata, truncation; and
losses, alone or together, which must never fail a bag (random patterns of them:
test_check_losses.py). Each is written as a bag with rosbags and checked in process.
"""

from lift_kinematics.bags.check import check_bag
import pytest
from support.bags import _options
from support.mutations import four_jerk_mutations, mutations
from support.session_bag import four_jerks_move, WAITS_FOR_JMOVE


@pytest.mark.parametrize('mutation', mutations(), ids=lambda m: m.id)
def test_mutation_gets_its_verdict(mutation, tmp_path):
    report = check_bag(mutation.write(tmp_path / 'bag'), _options(**mutation.options))
    text = report.text()
    if mutation.verdict == 'fail':
        assert report.problems, text
        assert any(mutation.problem in problem for problem in report.problems), text
    else:
        assert not report.problems, text
        assert bool(report.cut) == (mutation.verdict == 'cut'), text


@pytest.mark.skipif(not four_jerks_move(), reason=WAITS_FOR_JMOVE)
@pytest.mark.parametrize('mutation', four_jerk_mutations(), ids=lambda m: m.id)
def test_four_jerk_mutation_gets_its_verdict(mutation, tmp_path):
    """The four-jerk session (issue 24) checks exactly; a jerk or b announced otherwise fails."""
    test_mutation_gets_its_verdict(mutation, tmp_path)
