"""Car.estimates (every floor in one vectorised computation) equals the goal floor by floor.

The reference (support.estimate_reference) is the estimate as a copy of the car taking the
goal itself, floor by floor. Random cars (2 to 64 floors, regular and irregular spacing,
some journeys between floors short enough for condition C, one- and four-jerk ratings,
timed and power doors) are put in random states: at rest at a floor or between floors,
moving on a goal, re-targeted, stopping, canceled, the door opening, open or closing, a goal
waiting for the door to close, at the end instant of a motion and 1 ns either side; each
is estimated for all its floors and unknown ones, under the ratings, gentler limits, four
jerks, limits at a rating and 1 ulp either side, at the car's own speed and acceleration
1 ulp either side, and bad limits: every estimate must equal the reference's (the same int
ns, the same error text). A motion's extreme at the shaft's slack edge and ulps around it
is decided as the goal decides it, and the controller's measured-car rule is the one it
applied floor by floor.
"""

import copy
import math

import numpy as np
from support.controller_setup import started
from support.estimate_reference import reference_controller_estimate, reference_estimate
from support.motion_cases import threshold_bound

from lift_kinematics import arrival_times, LiftLimits, MotionState, plan_journey, plan_move
from lift_kinematics.car.door import Door
from lift_kinematics.car.door_motion import DoorDrive, PanelDoor
from lift_kinematics.car.rules import Car, motion_ns, motions_ns, Refused, Segment
from lift_kinematics.plan.floors import Floors

T0 = 100_000_000_000
DOOR_LIMITS = LiftLimits(0.3, 0.1, 0.2)


def ulp_steps(value):
    """Return ``value`` and 1 ulp either side."""
    return [float(np.nextafter(value, -math.inf)), value, float(np.nextafter(value, math.inf))]


def random_floors(rng):
    """Return random Floors: 2 to 64 floors, regular (3.5 m and others) or irregular."""
    count = int(rng.choice([2, 3, 5, 12, 64, 64, rng.integers(2, 65)]))
    offset = float(rng.choice([0.0, -7.0, rng.uniform(-50.0, 50.0)]))
    style = rng.integers(3)
    if style == 0:
        steps = np.full(count - 1, rng.choice([3.5, 3.0, 2.5, 4.2]))
    elif style == 1:
        steps = rng.uniform(1.0, 6.0, count - 1)
    else:  # short steps: journeys of condition C between neighbours
        steps = rng.uniform(0.01, 0.8, count - 1)
    heights = offset + np.concatenate(([0.0], np.cumsum(steps)))
    return Floors([f'F{i}' for i in range(count)], [float(h) for h in heights])


def random_ratings(rng):
    """Return random ratings: one jerk (fast or slow lift), sometimes four jerks and b."""
    v, a, j = rng.uniform(0.5, 4.0), rng.uniform(0.3, 1.5), rng.uniform(0.3, 3.0)
    if rng.random() < 0.15:
        jerks = rng.uniform(0.5, 1.0, 4) * j
        return LiftLimits(v, a, j, *(float(x) for x in jerks),
                          max_deceleration=float(a * rng.uniform(0.7, 1.0)))
    return LiftLimits(float(v), float(a), float(j))


def random_door(rng):
    """Return a timed door (times 0 to 4 s) or a power door, CLOSED from 0."""
    if rng.random() < 0.25:
        door_type = str(rng.choice(['center', 'side']))
        return PanelDoor(DoorDrive(float(rng.uniform(0.6, 1.6)), door_type, DOOR_LIMITS))
    return Door(float(rng.choice([0.0, rng.uniform(0.1, 4.0)])),
                float(rng.choice([0.0, rng.uniform(0.1, 4.0)])))


def random_car(rng):
    """Return a random car at rest at a floor or between floors, door closed."""
    floors = random_floors(rng)
    low, high = floors.bounds
    position = float(rng.choice(floors.heights)) if rng.random() < 0.7 else \
        float(rng.uniform(low, high))
    return Car(floors, random_ratings(rng), position, random_door(rng))


def advance(rng, car, now_ns):
    """Return a random later instant: a while on, or the end of the motion or door +-1 ns."""
    choice = rng.integers(4)
    if choice == 0:
        return now_ns + int(rng.integers(1, 12_000_000_000))
    ends = [car.segment.end_ns(), car.door.end_ns]
    if car._pending is not None:
        ends.append(car._pending.start_ns)
    end = int(rng.choice(ends)) + int(rng.integers(-1, 2))
    return max(end, now_ns)


def act(rng, car, now_ns, token):
    """Do one random thing to ``car`` at ``now_ns``: a goal, the door, a stop, a cancel."""
    names = car.floors.names
    choice = rng.integers(7)
    if choice <= 2:
        car.go_to_floor(token, str(rng.choice(names)), now_ns, open_door=bool(rng.random() < 0.5))
    elif choice == 6:  # to an end of the shaft: gentler limits then turn back beyond it
        car.go_to_floor(token, names[-1] if rng.random() < 0.5 else names[0], now_ns)
    elif choice == 3:
        try:
            car.set_door(bool(rng.random() < 0.7), now_ns)
        except Refused:
            pass
    elif choice == 4:
        car.stop(now_ns)
    else:
        car.cancel(token - 1, now_ns)


def requests(rng, car, now_ns):
    """Return random requested limits: ratings, gentler, at edges +-1 ulp, four jerks, bad."""
    ratings, state = car.ratings, car._state(now_ns)
    choice = rng.integers(9)
    if choice == 0:
        return {}
    if choice == 1:
        name = str(rng.choice(['max_velocity', 'max_acceleration', 'max_jerk']))
        return {name: float(rng.choice(ulp_steps(getattr(ratings, name))))}
    if choice == 2:
        if abs(state.velocity) < 0.01:  # (a journey at 1e-19 m/s would take 1e19 s)
            return {}
        return {'max_velocity': float(rng.choice(ulp_steps(abs(state.velocity))))}
    if choice == 3:
        if abs(state.acceleration) < 0.01:
            return {}
        return {'max_acceleration': float(rng.choice(ulp_steps(abs(state.acceleration))))}
    if choice == 4:
        return {'max_jerk': float(ratings.max_jerk * rng.uniform(0.2, 1.0)),
                'max_acceleration': float(ratings.max_acceleration * rng.uniform(0.3, 1.0))}
    if choice == 5:
        return {'jerk_start': float(ratings.max_jerk * rng.uniform(0.3, 1.0)),
                'jerk_stop': float(ratings.max_jerk * rng.uniform(0.3, 1.0))}
    if choice == 6:
        return {str(rng.choice(['max_velocity', 'max_jerk'])): float(rng.choice(
            [math.nan, -1.0, math.inf]))}
    return {'max_velocity': float(ratings.max_velocity * rng.uniform(0.3, 1.0))}


def asked_floors(rng, car):
    """Return the floors asked: all, shuffled, with unknown names and repeats."""
    names = list(car.floors.names)
    extra = ['nowhere', ''] + [str(rng.choice(names))]
    asked = names + extra[:int(rng.integers(0, 4))]
    rng.shuffle(asked)
    return asked


def assert_as_the_reference(car, floors, now_ns, **limits):
    """Assert Car.estimates of ``floors`` equals the reference's, floor by floor."""
    got = car.estimates(floors, now_ns, **limits)
    want = [reference_estimate(car, floor, now_ns, **limits) for floor in floors]
    for mine, theirs in zip(got, want):
        assert mine == theirs, (car.segment, car.door, now_ns, limits)
    assert len(got) == len(want)
    return got


def test_random_cars_and_states_estimate_as_the_goal_would_be_taken():
    rng = np.random.default_rng(20261225)
    seen = set()
    for case in range(500):
        car = random_car(rng)
        now_ns = T0
        for step in range(int(rng.integers(0, 4))):
            act(rng, car, now_ns, token=step)
            now_ns = advance(rng, car, now_ns)
        car._settle(now_ns)  # as any query does
        before = copy.copy(car)
        estimates = assert_as_the_reference(car, asked_floors(rng, car), now_ns,
                                            **requests(rng, car, now_ns))
        kept = (before.segment, before.door, before._pending)
        assert (car.segment, car.door, car._pending) == kept
        seen.add('moving' if car.moving(now_ns) else 'rest')
        seen.add(f'door {car.door.state(now_ns)}')
        seen.add('pending' if car._pending is not None else 'not pending')
        seen.add('four jerks' if not car.ratings.one_jerk else 'one jerk')
        for estimate in estimates:
            for kind in ('unknown floor', 'above the rating', 'cannot keep', 'leave the shaft',
                         'must be'):
                if kind in estimate.error:
                    seen.add(kind)
            if not estimate.error:
                seen.add('estimated')
    assert seen >= {'moving', 'rest', 'door OPEN', 'door OPENING', 'door CLOSING',
                    'door CLOSED', 'pending', 'four jerks', 'one jerk', 'unknown floor',
                    'above the rating', 'cannot keep', 'leave the shaft', 'must be',
                    'estimated'}, seen


def test_a_64_floor_building_at_rest_and_travelling():
    """3.5 m floors: journeys from rest end on whole ns (1.4 s a floor at full speed)."""
    floors = Floors([f'F{i}' for i in range(64)], [3.5 * i for i in range(64)])
    for ratings in (LiftLimits(2.5, 1.0, 2.0), LiftLimits(1.0, 1.2, 0.8)):
        car = Car(floors, ratings, 0.0)
        assert_as_the_reference(car, floors.names, T0)
        car.go_to_floor('up', 'F63', T0)
        for t_ns in range(T0 + 1, T0 + 60 * 10**9, 1_700_000_001):
            assert_as_the_reference(car, floors.names, t_ns)
            assert_as_the_reference(car, floors.names, t_ns, max_jerk=ratings.max_jerk / 2)


def test_an_extreme_at_the_shaft_slack_edge_and_ulps_around_it_is_the_goals_decision():
    """A re-target that turns back near the top: the top floor put where it reaches +-ulps."""
    ratings = LiftLimits(2.5, 1.0, 2.0)
    moving = Car(Floors(['B', 'T'], [0.0, 30.0]), ratings, 0.0)
    moving.go_to_floor('up', 'T', T0)
    now_ns = T0 + 9 * 10**9
    state = moving._state(now_ns)
    gentle = LiftLimits(2.5, 1.0, 1.0)
    high = plan_move(state, 0.0, gentle).extent[1]
    edge = threshold_bound(high, 1.0)  # the top at which the extreme is exactly at the edge
    decided = set()
    for top in [edge + k * math.ulp(edge) for k in range(-3, 4)]:
        car = Car(Floors(['B', 'M', 'T'], [0.0, 10.0, top]), ratings, 0.0)
        car.segment, car._motion_count = moving.segment, moving._motion_count
        (estimate, _, _) = assert_as_the_reference(car, ['B', 'M', 'T'], now_ns, max_jerk=1.0)
        decided.add(bool(estimate.error))
    assert decided == {True, False}


def test_the_measured_cars_level_floor_as_the_controller_applied_it():
    """Measured 4 mm off G, and level at G: the controller's estimates equal the reference's."""
    for position in (0.004, 0.0, 3.0):
        s = started(position)
        names = list(s.car.floors.names) + ['nowhere']
        for limits in ({}, {'max_velocity': 1.0}, {'max_velocity': 99.0}):
            now_ns, estimates = s.controller.estimate(names, **limits)
            assert estimates == reference_controller_estimate(s.controller, names, now_ns,
                                                              **limits)


def test_one_floor_is_the_same_as_many():
    car = Car(Floors(['A', 'B', 'C'], [0.0, 3.0, 6.0]), LiftLimits(2.5, 1.0, 2.0), 0.0)
    car.go_to_floor('g', 'C', T0)
    now_ns = T0 + 2 * 10**9
    assert [car.estimate(f, now_ns) for f in 'ABC'] == car.estimates(list('ABC'), now_ns)
    assert car.estimates([], now_ns) == []
    assert isinstance(car.segment, Segment) and car._state(now_ns) != MotionState(0.0, 0.0, 0.0)


def test_a_short_journey_from_rest_takes_plan_journeys_cube_root():
    """Condition C from rest: a floor where arrival_times' cube root (numpy's) ends 1 ns late.

    The distances searched are those of journeys of whole ns, and the ulps around them.
    """
    ratings = LiftLimits(2.5, 1.0, 2.0)
    rng = np.random.default_rng(3)
    for _ in range(200):
        duration = int(rng.integers(400_000_000, 1_990_000_000)) * 1e-9
        middle = 2.0 * ratings.max_jerk * (duration / 4.0) ** 3  # d = 2 j T1^3, T = 4 T1
        distances = np.array([middle + k * math.ulp(middle) for k in range(-40, 41)])
        vectorised = arrival_times(MotionState(0.0, 0.0, 0.0), distances, ratings).duration
        late = [float(d) for d, v in zip(distances.tolist(), motions_ns(vectorised))
                if v != motion_ns(plan_journey(float(d), ratings).duration)]
        if late:
            break
    assert late and late[0] < ratings.full_acceleration_distance
    floors = Floors(['G', 'S', 'T'], [0.0, late[0], 3.0])
    (_, short, _) = assert_as_the_reference(Car(floors, ratings, 0.0), floors.names, T0)
    assert short.arrival_ns == T0 + motion_ns(plan_journey(late[0], ratings).duration)


def test_motions_ns_is_motion_ns_of_each():
    """Whole ns and the ulps around them, random durations, 0, and beyond 1e6 s."""
    rng = np.random.default_rng(8)
    whole = [int(x) * 1e-9 for x in rng.integers(1, 10**15, 300)] + [1.4 * k for k in range(64)]
    durations = [0.0, 5e-324, 1e6, 3.7e6] + [float(x) for x in rng.uniform(0.0, 200.0, 300)]
    for x in whole:
        durations += ulp_steps(x)
    assert motions_ns(np.array(durations)) == [motion_ns(d) for d in durations]


def test_motion_ns_is_the_least_ns_that_has_ended_at_any_duration():
    """Whole ns and ulps around them up to 1e299 s: n * 1e-9 >= d and (n - 1) * 1e-9 < d.

    Beyond 2**53 ns (104 days) ints are floats 2 ns apart or more; a walk ns by ns took
    about 1e8 steps at 1e15 s (a goal or estimate at max_velocity 1e-15 hung the node).
    """
    rng = np.random.default_rng(9)
    durations = [0.0, 5e-324, 2.0 ** 53 * 1e-9, 1e15, 1e20, 1.7e299]
    durations += [float(x) for x in 10.0 ** rng.uniform(-10.0, 299.0, 300)]
    durations += [x for d in list(durations) for x in ulp_steps(d) if x >= 0.0]
    for duration in durations:
        n_ns = motion_ns(duration)
        assert n_ns * 1e-9 >= duration and (n_ns == 0 or (n_ns - 1) * 1e-9 < duration), duration


def test_an_estimate_at_an_absurdly_low_velocity_is_answered():
    """max_velocity 1e-15 m/s: 8 m in 8e15 s; answered at once, exact, not hung."""
    floors = Floors(['G', '1'], [0.0, 8.0])
    ratings = LiftLimits(2.5, 1.0, 2.0)
    car = Car(floors, ratings, 0.0)
    (estimate,) = car.estimates(['1'], T0, max_velocity=1e-15)
    duration = plan_move(MotionState(0.0, 0.0, 0.0), 8.0,
                         LiftLimits(1e-15, 1.0, 2.0)).duration
    assert estimate.error == '' and estimate.arrival_ns == T0 + motion_ns(duration)
    assert duration > 7e15
