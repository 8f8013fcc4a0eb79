"""The car's ratings through its controller, in process: a journey starts only within them.

``plan_journey`` with ``start`` reads the ratings under the lock, plans outside it (a large
plan takes a while) and starts under the lock again. A rating lowered in between must refuse
the start: the test lowers it from inside the planning (the controller's ``plan_journey``
hook), so the interleaving is the same on every run.
"""

import math
import re

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car import controller
from lift_kinematics.car.ratings import resolve_limits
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


# --- four jerks (issue 24) ---------------------------------------------------------------------
def test_four_jerk_ratings_are_set_each_as_given(monkeypatch):
    """A jerk rating set equal to max_jerk stays that value when max_jerk changes later."""
    s = Setup()
    c = s.controller
    assert c.set_parameters({'jerk_start': 0.5, 'jerk_stop': 2.0, 'max_deceleration': 0.8}) == ''
    assert s.car.ratings.jerks == (0.5, 2.0, 2.0, 2.0) and s.car.ratings.deceleration == 0.8
    assert c.set_parameters({'max_jerk': 3.0}) == ''  # j2, j3 follow (0); j4 stays 2.0
    assert s.car.ratings.jerks == (0.5, 3.0, 3.0, 2.0)
    reason = c.set_parameters({'max_jerk': 1.5})  # below jerk_stop: refused, nothing changes
    assert reason.startswith('jerk_stop 2.0 m/s^3 is above max_jerk 1.5 m/s^3'), reason
    assert s.car.ratings.jerks == (0.5, 3.0, 3.0, 2.0) and s.car.ratings.max_jerk == 3.0
    assert c.set_parameters({'max_jerk': 1.5, 'jerk_stop': 0.0}) == ''  # together: taken
    assert s.car.ratings.jerks == (0.5, 1.5, 1.5, 1.5)
    assert c.set_parameters({'jerk_start': 0.0, 'max_deceleration': 0.0}) == ''
    assert s.car.ratings == LiftLimits(RATINGS.max_velocity, RATINGS.max_acceleration, 1.5)


@pytest.mark.parametrize('name', ['jerk_start', 'jerk_end_accel', 'jerk_start_decel',
                                  'jerk_stop', 'max_deceleration'])
@pytest.mark.parametrize('value', [math.nan, math.inf, -1.0])
def test_a_bad_four_jerk_rating_is_refused_naming_it(name, value):
    s = Setup()
    reason = s.controller.set_parameters({name: value})
    assert name in reason, reason
    assert s.car.ratings == RATINGS


def test_four_jerk_journey_and_goal_plan_with_the_resolved_limits():
    """~/plan_journey and a goal of the controller plan exactly the request's limits."""
    s = Setup()
    assert s.controller.set_parameters({'jerk_start': 0.5, 'jerk_stop': 0.8,
                                        'max_deceleration': 0.7}) == ''
    ratings = s.car.ratings
    plan = s.controller.plan_journey(7.0, max_jerk=1.0)
    limits = resolve_limits(ratings, max_jerk=1.0)
    assert plan.journey == plan_journey(7.0, limits)
    assert limits.jerks == (0.5, 1.0, 1.0, 0.8) and limits.deceleration == 0.7
    with pytest.raises(ValueError, match='jerk_stop 0.9 m/s'):
        s.controller.plan_journey(7.0, jerk_stop=0.9)
    s.run(0.05)
    floor = s.car.floors.names[-1]
    now_ns, (estimate,) = s.controller.estimate([floor], jerk_start=0.3)
    assert s.controller.accept_goal('up', floor, jerk_start=0.3) is None
    segment = s.car.segment
    assert segment.limits == resolve_limits(ratings, jerk_start=0.3)
    assert segment.start_ns == now_ns and estimate.arrival_ns == segment.end_ns()
    assert segment.motion.duration == plan_journey(
        s.car.floors.height(floor) - segment.start.position, segment.limits).duration
