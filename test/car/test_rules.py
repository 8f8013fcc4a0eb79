"""Tests of the lift car's rules (lift_kinematics.car.rules), in process, with the clock passed in.

Every re-target is checked for continuity at its switch instant (position, velocity and
acceleration of the new motion at t = 0 equal the old motion's at that instant, exactly),
every goal for exact arrival (the reference ends at the floor height float itself), and the
floors a cancel or stop picks are recomputed here from the library's stopping_position.
"""

import math

from lift_kinematics import LiftLimits, plan_journey, plan_move, plan_stop, stopping_position
from lift_kinematics.car.rules import (
    ABORTED, CANCEL, CANCELED, Car, GOAL, JOURNEY, Refused, REST, RETARGET, STOP, SUCCEEDED)
from lift_kinematics.plan.floors import Floors
import numpy as np
import pytest
from support.constants import NS
from support.constants import SEVEN_FLOORS

T0 = 1_000 * NS  # the clock does not start at 0
# A basement, a tall ground floor, then 3.5 m storeys.
RATINGS = LiftLimits(2.5, 1.0, 2.0)
TOLERANCE = 1e-9  # limits kept up to rounding in dense samples


def ns(seconds):
    """Return ``seconds`` as whole ns."""
    return round(seconds * NS)


@pytest.fixture
def car():
    """Return a car resting at floor G (0 m) of SEVEN_FLOORS, rated at the paper's limits."""
    return Car(SEVEN_FLOORS, RATINGS, 0.0)


def state_of(reference):
    """Return (position, velocity, acceleration) of a Reference."""
    return reference.position, reference.velocity, reference.acceleration


def retarget(car, now_ns, act):
    """Run ``act()`` at ``now_ns`` and assert the reference is continuous across it.

    :return: what ``act`` returned
    """
    before = car.reference(now_ns)
    old_segment = car.segment
    result = act()
    after = car.reference(now_ns)
    if car.segment is not old_segment:
        assert car.segment.start_ns == now_ns
        assert after.time_ns == 0
        assert state_of(after) == state_of(before), 'discontinuous at the switch instant'
    return result


def assert_keeps_limits(segment, limits):
    """Sample the segment's motion densely and assert |V|, |A|, |J| stay within ``limits``."""
    times = np.linspace(0.0, segment.motion.duration, 2001)
    s = segment.motion.sample(times)
    assert np.all(np.abs(s.velocity) <= limits.max_velocity * (1 + TOLERANCE))
    assert np.all(np.abs(s.acceleration) <= limits.max_acceleration * (1 + TOLERANCE))
    assert np.all(np.abs(s.jerk) <= limits.max_jerk * (1 + TOLERANCE))


def arrive(car, token):
    """Advance to the end of the car's motion; return (end ns, the goal's Outcome)."""
    end_ns = car.segment.start_ns + math.ceil(car.segment.motion.duration * NS)
    assert car.goal_outcome(token, end_ns - 1) is None, 'ended before its motion did'
    outcome = car.goal_outcome(token, end_ns)
    assert outcome is not None
    assert car.goal_outcome(token, end_ns) is None  # collected once
    return end_ns, outcome


def first_floor_beyond(stop, direction):
    """Independent next-stoppable-floor rule: the first floor >= stop going up (<= down)."""
    heights = SEVEN_FLOORS.heights
    if direction > 0:
        ahead = [i for i, h in enumerate(heights) if h >= stop - 1e-9]
        return SEVEN_FLOORS.names[ahead[0]]
    ahead = [i for i, h in enumerate(heights) if h <= stop + 1e-9]
    return SEVEN_FLOORS.names[ahead[-1]]


# ---------------------------------------------------------------- at rest
def test_new_car_rests_at_its_position(car):
    """Before any motion: id 0, t 0, at rest at the start position; status at floor G."""
    reference = car.reference(T0)
    assert (reference.motion_id, reference.time_ns) == (0, 0)
    assert state_of(reference) == (0.0, 0.0, 0.0) and reference.jerk == 0.0
    assert car.segment.kind == REST and not car.moving(T0)
    status = car.status(T0)
    assert (status.current_floor, status.destination_floor, status.next_stoppable_floor,
            status.direction, status.position, status.velocity) == ('G', 'G', 'G', 0, 0.0, 0.0)


@pytest.mark.parametrize('position, words', [
    (18.5 + 1e-6, ['start_position', 'outside the shaft', '[-4.0, 18.5]', "'B1'", "'5'"]),
    (-4.1, ['outside the shaft']), (math.nan, ['finite', 'nan']),
])
def test_car_outside_the_shaft_refused(position, words):
    """A start (or re-home) position outside the shaft, or not finite, is refused."""
    with pytest.raises(ValueError) as error:
        Car(SEVEN_FLOORS, RATINGS, position)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_rehome_at_rest_inside_the_shaft(car):
    """A re-home at rest moves the car (id back to 0); outside the shaft it is refused."""
    car.rehome(2.0, T0)
    reference = car.reference(T0 + NS)
    assert (reference.motion_id, reference.position) == (0, 2.0)
    assert car.status(T0).current_floor == 'G' and car.status(T0).destination_floor == ''
    with pytest.raises(Refused, match='outside the shaft'):
        car.rehome(19.0, T0)
    assert car.reference(T0).position == 2.0


def test_stop_at_rest_does_nothing(car):
    """~/stop at rest: a summary, no new motion."""
    segment = car.segment
    assert car.stop(T0) == 'the car is at rest at 0.0 m'
    assert car.segment is segment


# ---------------------------------------------------------------- goals from rest
def test_goal_from_rest_is_peters_journey_and_arrives_exactly(car):
    """A goal from rest: plan_journey's duration, exact arrival at the floor height."""
    assert car.go_to_floor('g1', '3', T0) is None
    segment = car.segment
    assert (segment.kind, segment.motion_id, segment.start_ns) == (GOAL, 1, T0)
    journey = plan_journey(11.5, RATINGS)
    assert segment.motion.duration == pytest.approx(journey.duration, rel=1e-12)
    # The stream is the motion's closed form at exactly each ns; mid-way as the journey.
    t_ns = ns(2.345678901)
    reference = car.reference(T0 + t_ns)
    expected = journey.sample(t_ns * 1e-9)
    assert reference.time_ns == t_ns
    assert reference.position == pytest.approx(float(expected.position), abs=1e-12)
    assert reference.velocity == pytest.approx(float(expected.velocity), abs=1e-12)
    assert reference.distance == reference.position - 0.0
    assert_keeps_limits(segment, RATINGS)
    end_ns, outcome = arrive(car, 'g1')
    assert outcome.status == SUCCEEDED and outcome.floor == '3'
    assert outcome.position == 11.5  # the float itself
    assert outcome.journey_time == segment.motion.duration
    assert state_of(car.reference(end_ns)) == (11.5, 0.0, 0.0)
    assert not car.moving(end_ns)
    assert car.status(end_ns).current_floor == '3' == car.status(end_ns).destination_floor


def test_goal_for_the_floor_the_car_rests_at_succeeds_at_once(car):
    """The floor the car rests at: SUCCEEDED at once, nothing moves."""
    segment = car.segment
    outcome = car.go_to_floor('g', 'G', T0)
    assert outcome.status == SUCCEEDED and outcome.floor == 'G'
    assert (outcome.position, outcome.journey_time) == (0.0, 0.0)
    assert car.segment is segment and not car.goal_active('g')
    assert car.goal_outcome('g', T0) == outcome and car.goal_outcome('g', T0) is None


@pytest.mark.parametrize('floor, limits, words', [
    ('7', {}, ["unknown floor '7'", "'B1', 'G'"]),
    ('', {}, ["unknown floor ''"]),
    ('3', {'max_velocity': 3.0}, ['max_velocity 3.0', 'rating', '2.5']),
    ('3', {'max_acceleration': 1.5}, ['max_acceleration 1.5', 'rating']),
    ('3', {'max_jerk': 2.0000001}, ['max_jerk', 'rating']),
    ('3', {'max_velocity': -1.0}, ['max_velocity', '-1.0']),
    ('3', {'max_jerk': math.nan}, ['max_jerk', 'nan']),
], ids=['unknown', 'empty', 'v-above', 'a-above', 'j-above', 'negative', 'nan'])
def test_goal_the_car_cannot_serve_ends_at_once(car, floor, limits, words):
    """Unknown floor, a limit above a rating or not > 0: ABORTED at once with the reason."""
    segment = car.segment
    outcome = car.go_to_floor('bad', floor, T0, **limits)
    assert outcome.status == ABORTED
    assert outcome.message.startswith(f'goal to floor {floor!r} refused: ')
    for word in words:
        assert word in outcome.message, outcome.message
    assert (outcome.floor, outcome.position, outcome.journey_time) == ('G', 0.0, 0.0)
    assert car.segment is segment
    assert car.goal_outcome('bad', T0) == outcome


def test_goal_without_floors_refused():
    """A car with no floors refuses every goal, saying so."""
    car = Car(Floors(), RATINGS, 3.0)
    outcome = car.go_to_floor('g', 'G', T0)
    assert outcome.status == ABORTED and 'no floors' in outcome.message
    assert outcome.floor == ''


def test_gentler_goal_limits_are_kept(car):
    """A goal below the ratings keeps its own limits (0 = the rating)."""
    assert car.go_to_floor('g', '5', T0, max_velocity=1.0, max_jerk=0.5) is None
    assert car.segment.limits == LiftLimits(1.0, 1.0, 0.5)
    assert_keeps_limits(car.segment, LiftLimits(1.0, 1.0, 0.5))
    assert arrive(car, 'g')[1].position == 18.5


# ---------------------------------------------------------------- goals while moving
def test_goal_below_the_current_speed_refused_and_old_goal_continues(car):
    """At cruise (2.5 m/s) a goal limited to 1 m/s is refused; the old goal runs on."""
    car.go_to_floor('old', '5', T0)
    segment = car.segment
    t = T0 + ns(4.0)
    assert car.reference(t).velocity == 2.5
    outcome = car.go_to_floor('slow', '4', t, max_velocity=1.0)
    assert outcome.status == ABORTED and 'cannot keep these limits' in outcome.message
    assert car.segment is segment and car.goal_active('old')
    outcome = car.go_to_floor('gentle', '4', T0 + ns(1.5), max_acceleration=0.5)
    assert outcome.status == ABORTED, 'a = 1 m/s^2 now, the goal allows 0.5'
    assert arrive(car, 'old')[1].status == SUCCEEDED


def test_preempt_ahead(car):
    """A goal to a floor ahead while moving preempts the old one; continuous, exact.

    The old goal ends "preempted by ..."; the new motion keeps the limits and arrives exactly.
    """
    car.go_to_floor('old', '5', T0)
    switch = T0 + ns(3.3)
    assert retarget(car, switch, lambda: car.go_to_floor('new', '4', switch)) is None
    outcome = car.goal_outcome('old', switch)
    assert outcome.status == ABORTED
    assert outcome.message == "preempted by a goal to floor '4'"
    assert outcome.position == car.reference(switch).position
    assert outcome.journey_time == pytest.approx(3.3, abs=1e-9)
    assert car.segment.kind == RETARGET and car.segment.motion_id == 2
    assert car.segment.goal_floor == '4'
    assert_keeps_limits(car.segment, RATINGS)
    end_ns, outcome = arrive(car, 'new')
    assert (outcome.status, outcome.floor, outcome.position) == (SUCCEEDED, '4', 15.0)
    assert outcome.journey_time == pytest.approx(
        (end_ns - switch) * 1e-9, abs=1e-9)


def test_preempt_behind_reverses_through_zero_velocity(car):
    """A goal behind the car: it decelerates, reverses (V through 0) and arrives exactly."""
    car.go_to_floor('old', '5', T0)
    switch = T0 + ns(4.0)  # at 2.5 m/s, around 6.4 m
    retarget(car, switch, lambda: car.go_to_floor('new', '1', switch))
    segment = car.segment
    velocities = segment.motion.sample(np.linspace(0.0, segment.motion.duration, 2001)).velocity
    assert velocities.max() > 0.0 and velocities.min() < 0.0
    assert_keeps_limits(segment, RATINGS)
    assert car.status(switch + ns(0.5)).direction == 1
    assert car.status(segment.start_ns + ns(segment.motion.duration - 0.5)).direction == -1
    _, outcome = arrive(car, 'new')
    assert (outcome.floor, outcome.position) == ('1', 4.5)


def test_retargets_at_every_switch_instant_are_accepted_and_continuous(car):
    """Re-targets at each switch instant, and 1 ns either side: accepted, continuous, exact.

    The states at the switch times sit on the edge of the limits (a = a_max, v = v_max).
    """
    floors = ['5', 'B1', '4', '1', '3', 'G', '2']
    count = 0
    car.go_to_floor(0, '5', T0)
    for round_ in range(6):
        segment = car.segment
        for offset in (-1, 0, 1):
            switches = [segment.start_ns + ns(t) + offset for t in segment.motion.switch_times]
            for when in switches[:-1]:
                if not car.moving(when):
                    continue
                count += 1
                floor = floors[count % len(floors)]
                result = retarget(car, when, lambda: car.go_to_floor(count, floor, when))
                assert result is None, result
                assert car.goal_outcome(count - 1, when).status == ABORTED
                assert_keeps_limits(car.segment, RATINGS)
                break
    end_ns, outcome = arrive(car, count)
    assert outcome.position == SEVEN_FLOORS.height(outcome.floor)
    assert count >= 12


def test_random_retargets_continuous_and_exact():
    """Seeded random goals, cancels and stops at random instants (most mid-motion).

    Every switch is continuous, every motion keeps its limits, every arrival is exact.
    """
    rng = np.random.default_rng(9)
    car = Car(SEVEN_FLOORS, RATINGS, 0.0)
    now = T0
    counts = {'moving': 0, 'refused': 0, 'cancel': 0, 'stop': 0}
    for token in range(200):
        moving = car.moving(now)
        counts['moving'] += moving
        draw = rng.random()
        if moving and draw < 0.1:
            counts['cancel'] += retarget(car, now, lambda: car.cancel(token - 1, now))
        elif moving and draw < 0.2:
            counts['stop'] += 1
            retarget(car, now, lambda: car.stop(now))
        else:
            floor = str(rng.choice(SEVEN_FLOORS.names))
            limits = {}
            if draw > 0.7:  # gentler limits: refused if the car moves faster than they allow
                limits = {'max_velocity': float(rng.uniform(1.0, 2.5)),
                          'max_acceleration': float(rng.uniform(0.5, 1.0))}
            outcome = retarget(car, now, lambda: car.go_to_floor(token, floor, now, **limits))
            if outcome is not None and outcome.status == ABORTED:
                assert 'cannot keep' in outcome.message, outcome.message
                counts['refused'] += 1
            assert outcome is None or outcome.status in (SUCCEEDED, ABORTED)
        if car.segment.motion is not None:
            assert_keeps_limits(car.segment, car.segment.limits)
            end = car.segment.start_ns + math.ceil(car.segment.motion.duration * NS)
            assert state_of(car.reference(end)) == (car.segment.end_position, 0.0, 0.0)
            if car.segment.kind in (GOAL, RETARGET, CANCEL):
                assert car.segment.end_position in SEVEN_FLOORS.heights
        now += int(rng.integers(1, 8 * NS))
    assert counts['moving'] > 120 and counts['refused'] > 5, counts
    assert counts['cancel'] > 5 and counts['stop'] > 5, counts


def test_stop_after_the_ratings_were_lowered_keeps_the_motion_limits(car):
    """Ratings lowered below the car's speed mid-motion: ~/stop uses the motion's limits."""
    car.go_to_floor('g', '5', T0)
    when = T0 + ns(4.0)
    state = car.segment.state(when)
    car.ratings = LiftLimits(1.0, 0.5, 1.0)
    car.stop(when)
    assert car.segment.limits == RATINGS
    assert car.segment.motion.duration == plan_stop(state, RATINGS).duration


# ---------------------------------------------------------------- cancel and stop
def test_cancel_stops_at_the_next_stoppable_floor(car):
    """Cancel at cruise: the car stops at its next stoppable floor, CANCELED there.

    That is the first floor at or beyond its stopping position under the goal's limits.
    """
    car.go_to_floor('g', '5', T0, max_acceleration=0.8)
    limits = car.segment.limits
    when = T0 + ns(5.0)
    state = car.segment.state(when)
    stop = stopping_position(state, limits)
    expected = first_floor_beyond(stop, 1)
    assert car.next_stoppable_floor(when) == expected
    assert retarget(car, when, lambda: car.cancel('g', when)) is True
    assert car.segment.kind == CANCEL and car.segment.limits == limits
    assert car.cancel('g', when) is True  # a second cancel: still the same
    assert SEVEN_FLOORS.height(expected) >= stop
    assert car.status(when).destination_floor == expected
    assert_keeps_limits(car.segment, limits)
    end_ns, outcome = arrive(car, 'g')
    assert (outcome.status, outcome.floor) == (CANCELED, expected)
    assert outcome.position == SEVEN_FLOORS.height(expected)
    assert outcome.journey_time == pytest.approx((end_ns - T0) * 1e-9, abs=1e-9)
    assert car.cancel('g', end_ns) is False  # it has ended


def test_cancel_of_unknown_goal_rejected(car):
    """A cancel for a goal the car does not serve is rejected (False)."""
    assert car.cancel('nobody', T0) is False
    car.go_to_floor('g', '2', T0)
    assert car.cancel('other', T0 + NS) is False and car.segment.kind == GOAL


def test_cancel_at_the_start_instant_stays_at_the_floor(car):
    """Cancel at t = 0 of a goal: the stopping position is the floor the car is at."""
    car.go_to_floor('g', '3', T0)
    assert car.cancel('g', T0) is True
    assert car.goal_outcome('g', T0) == (CANCELED, "canceled: the car stopped at floor 'G'",
                                         'G', 0.0, 0.0)


def test_stop_is_the_shortest_stop_under_the_ratings(car):
    """~/stop mid-goal: the goal ends aborted, the car stops as plan_stop under the ratings.

    It comes to rest between floors; a new goal starts from there.
    """
    car.go_to_floor('g', '5', T0, max_velocity=2.0, max_acceleration=0.6)
    when = T0 + ns(4.0)
    state = car.segment.state(when)
    summary = retarget(car, when, lambda: car.stop(when))
    expected = plan_stop(state, RATINGS)
    assert car.segment.kind == STOP and car.segment.limits == RATINGS
    assert car.segment.motion.duration == expected.duration
    end = stopping_position(state, RATINGS)
    outcome = car.goal_outcome('g', when)
    assert outcome.status == ABORTED and outcome.message.startswith('stopped by ~/stop')
    assert outcome.position == pytest.approx(end, abs=1e-12)
    assert outcome.floor == SEVEN_FLOORS.nearest(end)
    assert 'between floors' in summary
    stopped_ns = when + math.ceil(expected.duration * NS)
    assert car.reference(stopped_ns).velocity == 0.0
    rest = car.reference(stopped_ns).position
    assert rest == pytest.approx(end, abs=1e-12)
    status = car.status(stopped_ns)
    assert (status.direction, status.destination_floor) == (0, '')
    assert car.go_to_floor('next', '1', stopped_ns) is None
    assert car.segment.start.position == rest


def test_status_while_moving_and_stopping(car):
    """The status during a goal up, at its first instant, and during a stop down."""
    car.go_to_floor('g', '3', T0)
    first = car.status(T0)
    assert (first.direction, first.destination_floor, first.velocity) == (1, '3', 0.0)
    mid = car.status(T0 + ns(3.0))
    assert mid.current_floor == SEVEN_FLOORS.nearest(car.reference(T0 + ns(3.0)).position)
    end_ns, _ = arrive(car, 'g')
    car.go_to_floor('down', 'B1', end_ns)
    when = end_ns + ns(4.0)
    car.stop(when)
    status = car.status(when + ns(0.2))
    assert status.direction == -1 and status.velocity < 0.0
    stop = car.segment.end_position
    assert status.destination_floor == SEVEN_FLOORS.at(stop)
    assert status.next_stoppable_floor == first_floor_beyond(
        stopping_position(car.segment.state(when + ns(0.2)), RATINGS), -1)


def test_feedback_values(car):
    """Feedback: the reference, |floor - position|, the time left, the floors."""
    car.go_to_floor('g', '4', T0)
    motion = car.segment.motion
    t_ns = ns(2.5)
    feedback = car.feedback(T0 + t_ns)
    s = motion.sample(t_ns * 1e-9)
    assert (feedback.position, feedback.velocity, feedback.acceleration) == \
        (float(s.position), float(s.velocity), float(s.acceleration))
    assert feedback.distance_to_go == abs(15.0 - float(s.position))
    assert feedback.remaining_time == motion.duration - t_ns * 1e-9
    assert feedback.current_floor == SEVEN_FLOORS.nearest(float(s.position))
    state = car.segment.state(T0 + t_ns)
    assert feedback.next_stoppable_floor == first_floor_beyond(
        stopping_position(state, RATINGS), 1)


# ---------------------------------------------------------------- plan_journey journeys
def test_journey_starts_at_rest_and_streams_start_plus_d(car):
    """A journey: the journey's own samples, position = start + D, id 1."""
    car.rehome(1.0, T0)
    journey = plan_journey(8.0, RATINGS)
    segment = car.start_journey(journey, T0)
    assert (segment.kind, segment.motion_id, segment.end_position) == (JOURNEY, 1, 9.0)
    reference = car.reference(T0 + ns(1.25))
    s = journey.sample(1.25)
    assert (reference.distance, reference.position) == (float(s.position),
                                                        1.0 + float(s.position))
    assert car.status(T0 + ns(1.0)).destination_floor == ''


def test_journey_refused_while_moving_and_outside_the_shaft(car):
    """A start while a goal moves is refused with its end; one leaving the shaft too."""
    with pytest.raises(Refused, match=r'would end at 19\.0 m, outside the shaft'):
        car.start_journey(plan_journey(19.0, RATINGS), T0)
    car.check_journey(plan_journey(18.5, RATINGS), T0)  # to the top floor: inside
    car.go_to_floor('g', '2', T0)
    with pytest.raises(Refused, match=r"moving \(a goal to floor '2'\): it ends in [0-9.]+ s"):
        car.start_journey(plan_journey(1.0, RATINGS), T0 + NS)
    # A plan-only check counts from where the car is now.
    position = car.reference(T0 + ns(3.0)).position
    with pytest.raises(Refused, match='outside the shaft'):
        car.check_journey(plan_journey(18.5 - position + 0.01, RATINGS), T0 + ns(3.0))
    car.check_journey(plan_journey(18.5 - position, RATINGS), T0 + ns(3.0))


def test_journey_refused_above_the_ratings_when_it_starts(car):
    """A journey planned under ratings since lowered does not start; within them it does."""
    journey = plan_journey(8.0, RATINGS)
    car.ratings = LiftLimits(2.5, 0.8, 2.0)
    with pytest.raises(Refused, match=r'^the ratings changed since the journey was planned: '
                                      r'max_acceleration 1\.0 m/s\^2 is above the rating'):
        car.start_journey(journey, T0)
    assert car.segment.motion is None
    car.ratings = LiftLimits(3.0, 1.0, 2.0)  # raised: the journey keeps within them
    assert car.start_journey(journey, T0).motion.journey is journey


def test_goal_preempts_a_streaming_journey(car):
    """A goal while a plan_journey journey streams replaces it continuously."""
    car.start_journey(plan_journey(12.0, RATINGS), T0)
    when = T0 + ns(2.2)
    assert retarget(car, when, lambda: car.go_to_floor('g', '1', when)) is None
    assert car.segment.motion_id == 2
    assert arrive(car, 'g')[1].position == 4.5


def test_rehome_refused_while_moving(car):
    """A re-home while a goal moves is refused, saying what moves the car."""
    car.go_to_floor('g', '2', T0)
    with pytest.raises(Refused, match='moving'):
        car.rehome(1.0, T0 + NS)


def test_plan_move_matches_goal_motion(car):
    """The goal's motion is plan_move from the exact state (the library's, not a copy)."""
    car.go_to_floor('g', '5', T0)
    when = T0 + ns(2.0)
    state = car.segment.state(when)
    car.go_to_floor('h', 'B1', when)
    expected = plan_move(state, -4.0, RATINGS)
    assert car.segment.motion.duration == expected.duration
    np.testing.assert_array_equal(car.segment.motion.switch_times, expected.switch_times)


def test_clock_going_back_rehomes_where_the_car_was(car):
    """A clock jump back mid-goal: the goal ends aborted, the car rests where it was."""
    car.go_to_floor('g', '5', T0)
    latest = T0 + ns(3.0)
    position = car.reference(latest).position
    summary = car.clock_went_back(latest, T0 - NS)
    assert summary == f"a goal to floor '5' dropped; car re-homed at rest at {position!r} m"
    outcome = car.goal_outcome('g', T0 - NS)
    assert outcome.status == ABORTED and outcome.position == position
    reference = car.reference(T0 - NS)
    assert (reference.motion_id, state_of(reference)) == (0, (position, 0.0, 0.0))
    assert car.go_to_floor('h', '1', T0 - NS) is None  # a new goal at once


def test_refused_goal_leaves_the_car_alone(car):
    """refuse_goal ends a goal at once with the reason (the node's clock not running)."""
    segment = car.segment
    outcome = car.refuse_goal('g', 'the node clock is not running', 0)
    assert outcome == (ABORTED, 'the node clock is not running', 'G', 0.0, 0.0)
    assert car.goal_outcome('g', 0) == outcome and car.segment is segment
