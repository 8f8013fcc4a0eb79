"""The arrival estimate (issue 15 section 3) in process: the controller on a hand-set clock.

For each state of the car (at rest, moving with floors ahead and behind, the door open,
opening or closing) the estimate of a floor is made at an instant and must be the arrival and
door-open instants worked out here (the door's fractions of its times, the paper's journey or
plan_move from the moving car's state, rounded up to the ns), then the goal is taken at
that same instant by a controller in the same state and run tick by tick: the car is at rest
at the floor from the estimated arrival nanosecond on (and not one ns before), and a goal
with ``open_door`` succeeds at the estimated door-open nanosecond (not one before), its door
transitions said at exactly those instants. Unknown floors and goals the car would refuse
get a per-floor error equal to the refusal; an RMF session holding the lift does not stop
an estimate.
"""

import math
import re

from lift_kinematics import LiftLimits, MotionState, plan_journey, plan_move
from lift_kinematics.car.rules import ABORTED, Estimate, Refused, SUCCEEDED
from lift_kinematics.car.controller import CLOCK_NOT_RUNNING
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.car.measured import NOT_MEASURED_YET
from lift_kinematics.car.rmf_adapter import RmfAdapter
from lift_kinematics.car.rmf_session import Request
import numpy as np
import pytest
from support.controller_setup import RATINGS, Setup, T0, TICK_NS
from support.constants import NS
from support.controller_setup import MeasuredSetup, started
from support.controller_setup import door_log
from support.constants import FIVE_FLOORS

OPENING_NS, CLOSING_NS = 2_500_000_000, 3_000_000_000  # the default door times


def at_rest(s):
    """Leave the car at rest at G, door closed."""


def moving(s):
    """Send the car from G to 3 and let 2 s pass (about 1.4 m up, 2 m/s)."""
    assert s.controller.accept_goal('before', '3') is None
    s.run(2.0)


def door_open(s):
    """Open the door at G, fully."""
    s.controller.set_door(True)
    s.run(3.0)


def door_opening(s):
    """Open the door at G for 1.0 s of its 2.5 s (0.4 open)."""
    s.controller.set_door(True)
    s.run(1.0)


def door_closing(s):
    """Open the door at G, then close it for 1.0 s of its 3.0 s (2/3 open)."""
    door_open(s)
    s.controller.set_door(False)
    s.run(1.0)


# The door each state leaves the car with.
DOOR_OF = {at_rest: CLOSED, moving: CLOSED, door_open: OPEN, door_opening: OPENING,
           door_closing: CLOSING}


def prepared(state):
    """Return a Setup (the clock at T0 + a few ticks) in ``state``."""
    s = Setup()
    s.run(0.05)
    state(s)
    return s


def run_to(s, t_ns):
    """Tick the controller on TICK_NS steps, then once at exactly ``t_ns``."""
    while s.now + TICK_NS < t_ns:
        s.run(TICK_NS / NS)
    s.now = t_ns
    s.controller.tick()


def first_ns(duration):
    """Return the first whole ns at which a motion of ``duration`` s has ended: t·1e-9 >= it."""
    t_ns = math.floor(duration * NS) - 2
    while t_ns * 1e-9 < duration:
        t_ns += 1
    return t_ns


def from_rest(height, limits=RATINGS):
    """Return the ns the paper's journey from rest at G (0 m) to ``height`` m takes."""
    return first_ns(plan_journey(height, limits).duration)


def from_moving(height, limits=RATINGS):
    """Return the ns to rest at ``height`` m from the state :func:`moving` leaves the car in.

    That state is the journey G to 3's at 2 s; plan_move from it, with ``limits``.
    """
    at = plan_journey(FIVE_FLOORS.height('3'), RATINGS).sample(2.0)
    state = MotionState(float(at.position), float(at.velocity), float(at.acceleration))
    return first_ns(plan_move(state, height, limits).duration)


def served(state, floor, motion_ns, closing_ns=0, opening_ns=OPENING_NS, **limits):
    """Estimate ``floor`` in ``state``, take the goal then and there, both as expected.

    Expected, in ns from now: the door closes first for ``closing_ns``, the car then moves
    for ``motion_ns`` (0: it rests at the floor) and arrives, and the door opens for
    ``opening_ns`` (0: it is open). Twice, in two controllers in the same state: without
    ``open_door`` the goal succeeds, at rest at the floor, at the arrival and not before;
    with it, the door opens from the arrival and the goal succeeds at the door-open
    instant, not before, its door transitions said at exactly their instants.
    """
    s = prepared(state)
    now_ns, (estimate,) = s.controller.estimate([floor], **limits)
    arrival = now_ns + closing_ns + motion_ns
    door_open = arrival + opening_ns
    assert now_ns == s.now and estimate == Estimate(floor, '', arrival, door_open)
    height = FIVE_FLOORS.height(floor)
    door = DOOR_OF[state]
    assert s.car.status(now_ns).door == door
    outcome = s.controller.accept_goal('closed', floor, **limits)
    if motion_ns == 0:  # at the floor: the goal closes the door there, at once if it is
        if door == CLOSED:
            assert (outcome.status, outcome.message) == (
                SUCCEEDED, f'the car is at floor {floor!r}')
        else:
            assert outcome is None and s.car.status(now_ns).door == CLOSING
    else:
        assert outcome is None
        run_to(s, arrival - 1)
        assert s.car.goal_outcome('closed', s.now) is None
        reference = s.car.reference(s.now)
        assert (reference.position, reference.velocity) != (height, 0.0)
        run_to(s, arrival)
        outcome = s.car.goal_outcome('closed', s.now)
        assert (outcome.status, outcome.floor) == (SUCCEEDED, floor), outcome
        assert s.car.segment.end_ns() == arrival
        assert s.car.status(arrival).door == CLOSED
    reference = s.car.reference(arrival)
    assert (reference.position, reference.velocity, reference.acceleration) == (
        height, 0.0, 0.0)

    s = prepared(state)
    assert s.controller.estimate([floor], **limits) == (now_ns, [estimate])
    outcome = s.controller.accept_goal('open', floor, open_door=True, **limits)
    if door_open == now_ns:  # the car is there with the door open already
        assert (outcome.status, outcome.message) == (
            SUCCEEDED, f'the car is at floor {floor!r}, door open')
        return
    assert outcome is None
    run_to(s, door_open - 1)
    assert s.car.goal_outcome('open', s.now) is None
    assert s.car.status(s.now).door == OPENING
    run_to(s, door_open)
    outcome = s.car.goal_outcome('open', s.now)
    assert (outcome.status, outcome.floor, outcome.position) == (SUCCEEDED, floor, height)
    assert outcome.journey_time == (door_open - now_ns) * 1e-9
    closed = [(now_ns + closing_ns, CLOSED)] if closing_ns else []
    opening = [(arrival, OPENING)] if motion_ns else []  # at the floor: since now, or before
    assert door_log(s, now_ns + 1) == closed + opening + [(door_open, OPEN)]


def test_at_rest_the_arrival_is_the_motion_and_the_door_its_opening_time():
    served(at_rest, '2', from_rest(FIVE_FLOORS.height('2')))


def test_at_the_floor_the_car_rests_at_arrival_is_now_and_the_door_opens():
    served(at_rest, 'G', 0)


@pytest.mark.parametrize('floor', ['2', '3', 'G', 'B1'])
def test_moving_a_retarget_ahead_or_behind_is_exact(floor):
    """Ahead of the car (2, and 3, where it goes) and behind it (G, B1: it turns back)."""
    served(moving, floor, from_moving(FIVE_FLOORS.height(floor)))


def test_a_slower_retarget_is_exact_and_one_the_car_cannot_keep_is_refused():
    slower = LiftLimits(RATINGS.max_velocity, RATINGS.max_acceleration, 1.0)
    served(moving, '2', from_moving(FIVE_FLOORS.height('2'), slower), max_jerk=1.0)
    s = prepared(moving)
    _, (estimate,) = s.controller.estimate(['2'], max_velocity=1.0)
    assert estimate.error.startswith(
        "goal to floor '2' refused: the car cannot keep these limits from its state now")
    assert (estimate.arrival_ns, estimate.door_open_ns) == (-1, -1)
    outcome = s.controller.accept_goal('slow', '2', max_velocity=1.0)
    assert (outcome.status, outcome.message) == (ABORTED, estimate.error)
    assert s.car.goal_floor() == '3'  # the car goes on as it was


@pytest.mark.parametrize('state, closing_ns, opening_ns', [
    (door_open, CLOSING_NS, 0),  # closes in full; at G it is open already
    (door_opening, 1_200_000_000, 1_500_000_000),  # 0.4 open: 0.4 of 3.0 s; 0.6 of 2.5 s
    (door_closing, 2_000_000_000, 833_333_334),  # 2/3 open: 2/3 of 3.0 s; 1/3 of 2.5 s
], ids=['open', 'opening', 'closing'])
def test_a_door_not_closed_closes_from_where_it_is_or_opens_on_at_the_floor(
        state, closing_ns, opening_ns):
    """To 1: the door closes first, taking the fraction of its time left; at G it opens."""
    served(state, '1', from_rest(FIVE_FLOORS.height('1')), closing_ns=closing_ns)
    served(state, 'G', 0, opening_ns=opening_ns)


def test_unknown_floors_and_refused_goals_are_errors_of_their_floor_only():
    s = prepared(at_rest)
    now_ns, estimates = s.controller.estimate(['nowhere', '1', '3'], max_velocity=2.0)
    nowhere, first, third = estimates
    assert nowhere.error.startswith("goal to floor 'nowhere' refused: unknown floor")
    assert (nowhere.arrival_ns, nowhere.door_open_ns) == (-1, -1)
    assert first.error == third.error == '' and first.arrival_ns < third.arrival_ns
    outcome = s.controller.accept_goal('g', 'nowhere')
    assert (outcome.status, outcome.message) == (ABORTED, nowhere.error)
    _, (too_fast,) = s.controller.estimate(['1'], max_velocity=10.0)
    assert 'above' in too_fast.error and too_fast.arrival_ns == -1
    assert s.controller.estimate([]) == (now_ns, [])


def test_before_the_clock_runs_there_is_no_estimate():
    s = Setup(now=0)
    with pytest.raises(Refused, match=re.escape(CLOCK_NOT_RUNNING)):
        s.controller.estimate(['1'])


def test_an_rmf_session_holding_the_lift_does_not_stop_an_estimate():
    s = Setup()
    s.controller.rmf = RmfAdapter('lift_a', FIVE_FLOORS.names)
    s.run(0.05)
    decision, reason = s.controller.rmf_request(Request(
        'lift_a', 'fleet_a', 1, '1', 0))  # REQUEST_AGV_MODE, DOOR_CLOSED
    assert reason == '' and s.controller.rmf.session.holder == 'fleet_a'
    now_ns, (estimate,) = s.controller.estimate(['2'])
    assert estimate.error == '' and estimate.arrival_ns > now_ns
    outcome = s.controller.accept_goal('g', '2')
    assert outcome.status == ABORTED and 'fleet_a' in outcome.message
    assert T0 < now_ns


def test_following_a_measured_car_the_level_floor_is_arrived_at_once():
    """4 mm above G (within levelling_tolerance): a goal to G succeeds at once, as estimated.

    Its door, though, opens after the reference's 4 mm motion (then the measured car must be
    level: the door-open instant is the earliest). Before a measurement there is no estimate.
    """
    waiting = MeasuredSetup()
    with pytest.raises(Refused, match=re.escape(NOT_MEASURED_YET)):
        waiting.controller.estimate(['G'])
    s = started(0.004)
    now_ns, (estimate,) = s.controller.estimate(['G'])
    assert estimate.error == '' and estimate.arrival_ns == now_ns
    moved = s.car.estimate('G', now_ns)  # the reference's own motion: 4 mm down
    assert now_ns < moved.arrival_ns and estimate.door_open_ns == moved.door_open_ns
    outcome = s.controller.accept_goal('g', 'G')
    assert outcome.status == SUCCEEDED and outcome.message.startswith(
        "the car is at floor 'G', level")


@pytest.mark.parametrize('limits', [
    {'max_velocity': math.nan}, {'max_acceleration': -1.0}, {'max_jerk': math.inf},
    {'max_velocity': float(np.nextafter(2.5, math.inf))}])
def test_a_bad_limit_is_every_floors_error_as_the_goals_refusal(limits):
    """NaN, negative, infinite, one ulp above the rating: the goal's own refusal, per floor."""
    s = prepared(at_rest)
    _, estimates = s.controller.estimate(['1', '2'], **limits)
    outcome = s.controller.accept_goal('g', '1', **limits)
    assert outcome.status == ABORTED and estimates[0].error == outcome.message
    assert estimates[1].error == outcome.message.replace("floor '1'", "floor '2'")
    assert all(e.arrival_ns == e.door_open_ns == -1 for e in estimates)
    _, (rated,) = s.controller.estimate(['1'], max_velocity=2.5)  # the rating itself
    assert rated.error == ''
