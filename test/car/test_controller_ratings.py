"""The car's ratings through its controller, in process: a journey starts only within them.

``plan_journey`` with ``start`` reads the ratings under the lock, plans outside it (a large
plan takes a while) and starts under the lock again. A rating lowered in between must refuse
the start: the test lowers it from inside the planning (the controller's ``plan_journey``
hook), so the interleaving is the same on every run.
"""

import re

from lift_kinematics import plan_journey
from lift_kinematics.car import controller
from lift_kinematics.car.rules import Refused
import pytest
from support.controller_setup import RATINGS, Setup

LOWERED = RATINGS.max_velocity - 0.5  # m/s


def test_a_rating_lowered_while_a_journey_is_planned_refuses_its_start(monkeypatch):
    s = Setup()
    s.run(0.05)
    planned = []

    def planned_while_the_rating_is_lowered(distance, limits):
        journey = plan_journey(distance, limits)
        assert s.controller.set_parameters({'max_velocity': LOWERED}) == ''
        planned.append(journey)
        return journey

    monkeypatch.setattr(controller, 'plan_journey', planned_while_the_rating_is_lowered)
    message = (f'the ratings changed since the journey was planned: max_velocity '
               f'{RATINGS.max_velocity!r} m/s is above the rating of this car, {LOWERED!r} m/s '
               '(parameter max_velocity)')
    with pytest.raises(Refused, match=re.escape(message)):
        s.controller.plan_journey(11.5, start=True)
    assert planned[0].limits == RATINGS  # planned under the ratings read before
    s.run(0.05)
    assert not s.car.moving(s.now) and s.listener.of('motion') == []
    monkeypatch.undo()
    plan = s.controller.plan_journey(11.5, start=True)  # planned under the lowered rating
    assert (plan.journey_id, plan.journey.limits.max_velocity) == (1, LOWERED)
