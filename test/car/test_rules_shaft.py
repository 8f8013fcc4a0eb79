"""The car never leaves the shaft (issue 14, section 1), in process, with the clock passed in.

The default building (floors B1 at -4 m to 10 at 36 m) and ratings (2.5 m/s, 1 m/s^2,
2 m/s^3). Extremes are computed here by hand where a closed form exists (a reversal from
cruise) and else by zooming into dense samples, never by Motion.extent. An extreme within
ROUNDING_M beyond an end is taken, one beyond 2 * ROUNDING_M refused.
"""

import math
import re

from lift_kinematics import LiftLimits, plan_journey, plan_move, stopping_position
from lift_kinematics.car.announcement import announce, rebuild
from lift_kinematics.car.rules import (
    ABORTED, Car, CANCEL, CANCELED, RETARGET, Refused, STOP, SUCCEEDED)
from lift_kinematics.plan.floors import Floors, ROUNDING_M, SHAFT_SLACK_M
import numpy as np
import pytest
from support.motion_cases import refined_extremes as extremes
from support.constants import NS
from support.constants import CONFIG_BUILDING

BOTTOM, TOP = -4.0, 36.0
RATINGS = LiftLimits(2.5, 1.0, 2.0)
GENTLE = LiftLimits(2.5, 0.3, 2.0)  # a goal's limits the speed-up's end can keep
WITHIN = ROUNDING_M  # beyond an end by this: taken
BEYOND = float(np.nextafter(2.0 * ROUNDING_M, math.inf))  # beyond an end by this: refused


def reversal_reach(v, a, j):
    """Return how far a car at cruise v (a0 = 0) runs on reversing under a, j (m).

    Jerk to a, then a held until V = 0.
    """
    return v * a / j - a ** 3 / (6.0 * j * j) + (v - a * a / (2.0 * j)) ** 2 / (2.0 * a)


def first_past(car, position, direction):
    """Return the first whole ms the car's reference (on a run from rest) is past ``position``.

    The run is monotone: bisection over the ms of its motion.
    """
    lo, hi = -1, math.ceil(car.segment.motion.duration * 1000)  # ms: not past, past

    def past(ms):
        return direction * (car.reference(ms * 1_000_000).position - position) > 0.0
    assert past(hi)
    while hi - lo > 1:
        middle = (lo + hi) // 2
        lo, hi = (lo, middle) if past(middle) else (middle, hi)
    return hi * 1_000_000


def running(origin, floor, past, direction):
    """Return a car resting at ``origin``, sent to ``floor``, and the ms it passes ``past``."""
    car = Car(CONFIG_BUILDING, RATINGS, CONFIG_BUILDING.height(origin))
    assert car.go_to_floor('run', floor, 0) is None
    return car, first_past(car, past, direction)


def numbers(message):
    """Return the floats in ``message``."""
    return [float(x) for x in re.findall(r'-?\d+\.\d+(?:e-?\d+)?', message)]


def assert_refused(car, token, floor, now, extreme, limits):
    """Assert a goal reaching ``extreme`` m ends aborted, naming it and the overshoot.

    The car keeps what it was doing.
    """
    segment = car.segment
    outcome = car.go_to_floor(token, floor, now, **limits)
    assert outcome is not None and outcome.status == ABORTED, outcome
    assert 'would leave the shaft' in outcome.message, outcome.message
    reach, overshoot = numbers(outcome.message)[:2]
    end = TOP if extreme > TOP else BOTTOM
    assert reach == pytest.approx(extreme, abs=1e-12)
    assert overshoot == pytest.approx(abs(extreme - end), abs=1e-12)
    assert ('above the top floor' if end == TOP else 'below the lowest floor') in outcome.message
    assert car.segment is segment and car.goal_active('run')
    return outcome


# ---------------------------------------------------------------- the cases
def test_goal_past_28_m_to_8_with_gentle_limits_refused():
    """Issue 14: '1' -> '10', past 28 m at 2.5 m/s a goal to '8' with a = 0.15, j = 0.3.

    It would reverse at 49.46 m (13.46 m above '10'): refused; the car goes on to '10'.
    """
    car, now = running('1', '10', 28.0, 1)
    state = car.segment.state(now)
    assert state.velocity == 2.5 and state.acceleration == 0.0
    extreme = state.position + reversal_reach(2.5, 0.15, 0.3)
    assert round(extreme, 1) == 49.5
    limits = {'max_acceleration': 0.15, 'max_jerk': 0.3}
    assert_refused(car, 'gentle', '8', now, extreme, limits)
    assert extremes(plan_move(state, 29.0, LiftLimits(2.5, 0.15, 0.3)))[1] == pytest.approx(
        extreme, abs=1e-12)
    end_ns = math.ceil(car.segment.motion.duration * NS)
    outcome = car.goal_outcome('run', end_ns)
    assert (outcome.status, outcome.floor, outcome.position) == (SUCCEEDED, '10', 36.0)


def test_goal_past_4_m_down_to_g_with_gentle_limits_refused():
    """The same at the bottom: '10' -> 'B1', past 4 m a goal to 'G' would reach -17.46 m."""
    car, now = running('10', 'B1', 4.0, -1)
    state = car.segment.state(now)
    assert state.velocity == -2.5 and state.acceleration == 0.0
    extreme = state.position - reversal_reach(2.5, 0.15, 0.3)
    assert round(extreme, 1) == -17.5
    assert_refused(car, 'gentle', 'G', now, extreme, {'max_acceleration': 0.15, 'max_jerk': 0.3})
    outcome = car.goal_outcome('run', math.ceil(car.segment.motion.duration * NS))
    assert (outcome.status, outcome.position) == (SUCCEEDED, -4.0)


def test_goal_to_the_floor_it_runs_to_with_gentle_limits_refused():
    """Running '1' -> '10', past 26 m a goal to '10' itself with a = 0.1, j = 0.2: 57.9 m."""
    car, now = running('1', '10', 26.0, 1)
    state = car.segment.state(now)
    extreme = state.position + reversal_reach(2.5, 0.1, 0.2)
    assert round(extreme, 1) == 57.9
    assert_refused(car, 'gentle', '10', now, extreme, {'max_acceleration': 0.1, 'max_jerk': 0.2})


def test_stop_under_lowered_ratings_ends_inside():
    """At 32 m, 2.5 m/s on a run to '10', ratings lowered to a = 0.3, j = 0.5, then ~/stop.

    Under the lowered ratings it ended at 43.17 m; with, limit by limit, the larger of the
    ratings and the motion's limits (the motion's here) it ends v^2/(2a) + v a/(2j) = 3.75 m on.
    """
    car, now = running('1', '10', 32.0, 1)
    state = car.segment.state(now)
    car.ratings = LiftLimits(2.5, 0.3, 0.5)
    car.stop(now)
    assert car.segment.kind == STOP and car.segment.limits == RATINGS
    assert car.segment.end_position == pytest.approx(state.position + 3.75, abs=1e-12)
    assert car.segment.end_position <= TOP
    assert extremes(car.segment.motion)[1] == pytest.approx(state.position + 3.75, abs=1e-12)


def test_stop_takes_the_larger_of_ratings_and_motion_limits_limit_by_limit():
    """A goal at v = 2, a = 0.5, ratings lowered to a = 0.3, j = 1: the stop keeps 2.5, 0.5, 2."""
    car = Car(CONFIG_BUILDING, RATINGS, 0.0)
    car.go_to_floor('g', '8', 0, max_velocity=2.0, max_acceleration=0.5)
    car.ratings = LiftLimits(2.5, 0.3, 1.0)
    car.stop(10 * NS)
    assert car.segment.limits == LiftLimits(2.5, 0.5, 2.0)


# ---------------------------------------------------------------- taken and refused at the ends
def placed_reversal(end, offset, j=0.3):
    """Return a car at cruise towards ``end`` and a goal's limits reversing ``offset`` beyond.

    The car runs from the far end at 2.5 m/s; at the whole ms it passes 25 m before ``end``
    a goal back (max_acceleration found by bisection on the closed form, to the last bit) would
    reverse ``offset`` m beyond ``end``. Returns (car, now, limits, its extreme).
    """
    direction = 1 if end == TOP else -1
    car, now = running('G' if end == TOP else '9', '10' if end == TOP else 'B1',
                       end - direction * 25.0, direction)
    position = car.segment.state(now).position
    goal = end + direction * offset
    lo, hi = 0.1, 1.0  # the reach falls as a grows
    for _ in range(200):
        middle = 0.5 * (lo + hi)
        if middle in (lo, hi):
            break
        if direction * (position + direction * reversal_reach(2.5, middle, j) - goal) > 0.0:
            lo = middle
        else:
            hi = middle
    a_best = min((lo, hi), key=lambda x: abs(position + direction * reversal_reach(2.5, x, j)
                                             - goal))
    return car, now, {'max_acceleration': a_best, 'max_jerk': j}, \
        position + direction * reversal_reach(2.5, a_best, j)


@pytest.mark.parametrize('end', [TOP, BOTTOM], ids=['top', 'bottom'])
def test_reversal_within_rounding_taken_beyond_twice_refused(end):
    """A re-target from cruise reversing ROUNDING_M beyond an end is taken.

    One reversing just beyond 2 * ROUNDING_M is refused, the car unchanged. Cruise at
    v0 = v is an edge state.
    """
    direction = 1 if end == TOP else -1
    floor = '9' if end == TOP else 'G'
    car, now, limits, extreme = placed_reversal(end, BEYOND)
    assert direction * (extreme - end) == pytest.approx(BEYOND, abs=1e-14)
    assert direction * (extremes(plan_move(car.segment.state(now), CONFIG_BUILDING.height(floor),
                                           LiftLimits(2.5, **limits)))[(direction + 1) // 2]
                        - end) > 1.5 * ROUNDING_M
    assert_refused(car, 'beyond', floor, now, extreme, limits)
    car, now, limits, extreme = placed_reversal(end, WITHIN)
    assert direction * (extreme - end) == pytest.approx(WITHIN, abs=1e-14)
    assert car.go_to_floor('within', floor, now, **limits) is None
    assert car.segment.kind == RETARGET
    assert direction * (extremes(car.segment.motion)[(direction + 1) // 2] - end) == \
        pytest.approx(WITHIN, abs=1e-13)


def speed_up_reversal(end, rest):
    """Return (car, now, extreme): a car from ``rest`` to the ``end`` floor, in its speed-up.

    ``now`` is 3/4 through its speed-up's last jerk phase (an edge state: v0 + a0|a0|/(2j)
    = v, |a0| about 0.25 m/s^2); ``extreme`` the zoomed-in extreme of the goal back to the
    far floor from there under GENTLE.
    """
    car = Car(CONFIG_BUILDING, RATINGS, rest)
    assert car.go_to_floor('run', '10' if end == TOP else 'B1', 0) is None
    switches = car.segment.motion.switch_times
    now = round((0.25 * switches[1] + 0.75 * switches[2]) * NS)
    state = car.segment.state(now)
    speed = abs(state.velocity) + state.acceleration ** 2 / (2.0 * RATINGS.max_jerk)
    assert speed == pytest.approx(2.5, abs=1e-12)
    far = CONFIG_BUILDING.height('B1' if end == TOP else '10')
    low, high = extremes(plan_move(state, far, GENTLE))
    return car, now, high if end == TOP else low


@pytest.mark.parametrize('end', [TOP, BOTTOM], ids=['top', 'bottom'])
def test_reversal_from_the_speed_up_edge_near_an_end(end):
    """From the speed-up's edge, a goal back reversing ROUNDING_M beyond an end is taken.

    One just beyond 2 * ROUNDING_M is refused.

    The speed-up is the same from any rest position (the run is long enough to cruise), so
    the reversal's extreme moves with the rest position: placed there, then checked here.
    """
    direction = 1 if end == TOP else -1
    rest = end - direction * 20.0
    _, _, reach = speed_up_reversal(end, rest)
    far = 'B1' if end == TOP else '10'
    for offset, taken in [(WITHIN, True), (BEYOND, False)]:
        car, now, extreme = speed_up_reversal(end, end + direction * offset - (reach - rest))
        assert direction * (extreme - end) == pytest.approx(offset, abs=2e-14)
        if taken:
            assert car.go_to_floor('back', far, now, max_acceleration=0.3) is None
            assert car.segment.kind == RETARGET
        else:
            assert_refused(car, 'back', far, now, extreme, {'max_acceleration': 0.3})


@pytest.mark.parametrize('end', [TOP, BOTTOM], ids=['top', 'bottom'])
def test_journey_at_the_threshold(end):
    """A journey ending exactly SHAFT_SLACK_M beyond an end is taken, one ulp further refused.

    ROUNDING_M beyond: taken; just beyond 2 * ROUNDING_M: refused.
    """
    direction = 1 if end == TOP else -1
    car = Car(CONFIG_BUILDING, RATINGS, end - direction * 6.0)
    start = car.reference(0).position
    for beyond, taken in [(SHAFT_SLACK_M, True), (WITHIN, True), (BEYOND, False)]:
        goal = end + direction * beyond
        for last, ok in [(goal, taken), (float(np.nextafter(goal, direction * math.inf)),
                                         taken and beyond != SHAFT_SLACK_M)]:
            journey_distance = last - start  # exact: Sterbenz
            assert start + journey_distance == last
            journey = plan_journey(journey_distance, RATINGS)
            if ok:
                car.check_journey(journey, 0)
            else:
                with pytest.raises(Refused, match='outside the shaft'):
                    car.check_journey(journey, 0)


# ---------------------------------------------------------------- cancel and stop stay inside
def reversing_at_the_top():
    """Return a car whose goal back reverses ROUNDING_M above the top floor, mid-braking.

    Returns (car, now, state now): braking in the first half of the time to the reversal.
    """
    car, now, limits, _ = placed_reversal(TOP, WITHIN)
    assert car.go_to_floor('back', '9', now, **limits) is None
    motion = car.segment.motion
    times = np.linspace(0.0, motion.duration, 20001)
    turn = times[np.argmax(motion.sample(times).position)]
    now += round(0.5 * turn * NS)
    return car, now, car.segment.state(now)


def test_cancel_near_a_reversal_at_the_top_stays_inside():
    """A cancel while reversing just below the top floor stays inside.

    The corner: the stopping point lies above the top floor (the reversal brakes harder
    than the stop), so the motion to the next stoppable floor ('10') would leave the shaft;
    the cancel goes to the nearest floor back whose motion stays inside, and arrives there.
    """
    car, now, state = reversing_at_the_top()
    limits = car.segment.limits
    assert stopping_position(state, limits) > TOP + 1e-4
    assert car.next_stoppable_floor(now) == '10'
    assert extremes(plan_move(state, TOP, limits))[1] > TOP + 1e-4
    assert car.cancel('back', now) is True
    assert car.segment.kind == CANCEL and car.segment.limits == limits
    floor = car.segment.goal_floor
    assert floor == '9'  # the nearest floor back: its motion is the goal's own
    assert extremes(car.segment.motion)[1] <= TOP + SHAFT_SLACK_M
    end_ns = now + math.ceil(car.segment.motion.duration * NS)
    outcome = car.goal_outcome('back', end_ns)
    assert (outcome.status, outcome.floor, outcome.position) == (CANCELED, floor, 32.5)


def test_stop_near_a_reversal_at_the_top_stays_inside():
    """A stop while reversing just below the top floor stays inside.

    The same corner, the ratings lowered to the goal's limits: the shortest stop would end
    above the top floor, so the car comes to rest at the nearest position whose motion
    (reversing) stays inside: its extreme is at the top floor, to ROUNDING_M.
    """
    car, now, state = reversing_at_the_top()
    limits = car.segment.limits
    car.ratings = limits  # lowered to the goal's: the stop keeps them
    stop_end = stopping_position(state, limits)
    assert stop_end > TOP + 1e-4
    summary = car.stop(now)
    segment = car.segment
    assert segment.kind == STOP and segment.limits == limits and 'at rest at' in summary
    low, high = extremes(segment.motion)
    assert TOP - ROUNDING_M <= high <= TOP + SHAFT_SLACK_M
    assert segment.end_position < stop_end
    end_ns = now + math.ceil(segment.motion.duration * NS)
    assert car.reference(end_ns).velocity == 0.0 and not car.moving(end_ns)
    # check-bag rebuilds that stop from its announcement, exactly.
    a = announce(segment.motion_id, STOP, '', now, segment.motion)
    rebuilt = rebuild(a.kind, a.start, a.target, a.distance, a.limits)
    t = np.linspace(0.0, segment.motion.duration, 101)
    assert [x.tolist() for x in rebuilt.stream_values(t)] == [
        x.tolist() for x in segment.motion.stream_values(t)]


def test_random_goals_cancels_and_stops_never_leave_the_shaft():
    """No goal, cancel or stop leaves the shaft, over seeded random ones.

    Seeded random goals (gentle limits too), cancels and stops at random instants, many
    near the ends (ratings lowered for half the stops): every motion the car takes stays
    inside, by zoomed-in samples; every cancel is accepted.
    """
    rng = np.random.default_rng(1405)
    car = Car(CONFIG_BUILDING, RATINGS, 30.0)
    now = 0
    counts = {'refused': 0, 'cancel': 0, 'stop': 0, 'taken': 0}
    token = 0
    for _ in range(400):
        draw = rng.random()
        moving = car.moving(now)
        if moving and draw < 0.15 and car.goal_active(token):
            assert car.cancel(token, now) is True
            counts['cancel'] += 1
        elif moving and draw < 0.25:
            if rng.random() < 0.5:
                car.ratings = LiftLimits(2.5, float(rng.uniform(0.2, 1.0)),
                                         float(rng.uniform(0.3, 2.0)))
            car.stop(now)
            counts['stop'] += 1
            car.ratings = RATINGS
        else:
            token += 1
            floor = str(rng.choice(CONFIG_BUILDING.names[:2] + CONFIG_BUILDING.names[-3:]))
            limits = {}
            if draw > 0.5:
                limits = {'max_acceleration': float(rng.uniform(0.1, 0.6)),
                          'max_jerk': float(rng.uniform(0.2, 2.0))}
            outcome = car.go_to_floor(token, floor, now, **limits)
            if outcome is not None and 'leave the shaft' in outcome.message:
                counts['refused'] += 1
            elif outcome is None:
                counts['taken'] += 1
        if car.segment.motion is not None:
            low, high = extremes(car.segment.motion, count=501)
            assert BOTTOM - SHAFT_SLACK_M <= low and high <= TOP + SHAFT_SLACK_M, car.segment
        now += int(rng.integers(NS // 10, 6 * NS))
    assert counts['refused'] > 5 and counts['cancel'] > 20 and counts['stop'] > 20, counts


def test_cancels_and_stops_while_reversing_near_an_end_stay_inside():
    """Cancels and stops at random instants of reversals placed within 3 cm of an end.

    Seeded: either end, the goal's jerk 0.3 to 2 m/s^3 (its acceleration placing the
    reversal 0 to 3 cm inside the end, or ROUNDING_M beyond), the instant anywhere before
    the turn; a stop under the ratings, under ratings lowered to the goal's limits, or
    under random lowered ones. Every cancel and stop stays inside (zoomed-in samples) and
    comes to rest; the corners (a cancel past the next stoppable floor, a stop not the
    shortest one) are taken often.
    """
    rng = np.random.default_rng(1406)
    corners = {'cancel': 0, 'stop': 0}
    for case in range(400):
        end = TOP if case % 2 else BOTTOM
        direction = 1 if end == TOP else -1
        offset = WITHIN if rng.random() < 0.2 else -float(rng.uniform(0.0, 0.03))
        car, now, limits, _ = placed_reversal(end, offset, j=float(rng.uniform(0.3, 2.0)))
        assert car.go_to_floor('back', '9' if end == TOP else 'G', now, **limits) is None
        motion = car.segment.motion
        times = np.linspace(0.0, motion.duration, 4001)
        turn = times[np.argmax(direction * motion.sample(times).position)]
        now += int(rng.integers(1, round(turn * NS)))
        goal_limits = car.segment.limits
        if case % 4 < 2:
            naive = car.next_stoppable_floor(now)
            assert car.cancel('back', now) is True
            corners['cancel'] += car.segment.goal_floor != naive
        else:
            car.ratings = [RATINGS, goal_limits, LiftLimits(
                2.5, float(rng.uniform(0.1, 1.0)), float(rng.uniform(0.2, 2.0)))][case % 3]
            state = car.segment.state(now)
            car.stop(now)
            shortest = LiftLimits(*(max(x, y) for x, y in zip(
                (car.ratings.max_velocity, car.ratings.max_acceleration, car.ratings.max_jerk),
                (goal_limits.max_velocity, goal_limits.max_acceleration, goal_limits.max_jerk))))
            corners['stop'] += car.segment.end_position != stopping_position(state, shortest)
        low, high = extremes(car.segment.motion)
        assert BOTTOM - SHAFT_SLACK_M <= low and high <= TOP + SHAFT_SLACK_M, (case, car.segment)
        end_ns = car.segment.start_ns + math.ceil(car.segment.motion.duration * NS)
        assert state_now(car, end_ns) == (car.segment.end_position, 0.0, 0.0)
    print(f'corners taken: {corners}')
    assert corners['cancel'] > 30 and corners['stop'] > 10, corners


def state_now(car, now_ns):
    """Return (position, velocity, acceleration) of the car's reference at ``now_ns``."""
    reference = car.reference(now_ns)
    return reference.position, reference.velocity, reference.acceleration


@pytest.mark.parametrize('end', [TOP, BOTTOM], ids=['top', 'bottom'])
def test_goal_from_rest_at_rounding_beyond_an_end_is_taken(end):
    """A car resting ROUNDING_M beyond an end (a home the shaft allows) takes a goal.

    A goal from rest is Peters' journey, monotone: its extent is its start and its floor.
    """
    car = Car(CONFIG_BUILDING, RATINGS, end + (WITHIN if end == TOP else -WITHIN))
    assert car.go_to_floor('g', '5', 0) is None
    assert extremes(car.segment.motion) == tuple(sorted((car.segment.start.position, 18.5)))


def test_no_floors_no_bounds():
    """With no floors the shaft is unbounded: any journey starts, a stop is the shortest."""
    car = Car(Floors(), RATINGS, 0.0)
    car.check_journey(plan_journey(1e6, RATINGS), 0)
    car.start_journey(plan_journey(-1e3, RATINGS), 0)
    state = car.segment.state(5 * NS)
    car.stop(5 * NS)
    assert car.segment.end_position == stopping_position(state, RATINGS)
