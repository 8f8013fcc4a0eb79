"""check-bag on right bags that lost messages at random: every one passes.

Each pattern (:func:`support.mutations.loss_patterns`, seeded) drops 1 to 50 messages of
random topics (every stream, the car state, the trajectories) at random places of the
golden bag or of the session (:mod:`support.session_bag`): what a recorder that loses
messages leaves. Losses alone never fail a bag.
"""

from lift_kinematics.bags.check import check_bag
import pytest
from support.bags import _options
from support.mutations import loss_patterns

PATTERNS = 12  # per base bag


@pytest.mark.parametrize('mutation', loss_patterns(PATTERNS), ids=lambda m: m.id)
def test_random_losses_pass(mutation, tmp_path):
    report = check_bag(mutation.write(tmp_path / 'bag'), _options())
    assert not report.problems, report.text()
