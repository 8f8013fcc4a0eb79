"""Tests of what ~/journey says of each motion and of rebuilding it (car.announcement).

In process, no node: a Car (the node's rules, clock passed in) runs a journey, a goal, a
re-target ahead and one behind (a reversal), a cancel and a stop. Each announcement is
compared with values planned here straight from the library (plan_journey, plan_move,
plan_stop from the car's reference at the start instant), and the motion rebuilt from the
announcement alone must give the car's reference exactly at every ns sampled.
"""

from lift_kinematics import LiftLimits, MotionState, plan_journey, plan_move, plan_stop
from lift_kinematics.car.announcement import announce, KIND_CODES, KIND_NAMES, rebuild
from lift_kinematics.car.rules import CANCEL, Car, GOAL, JOURNEY, RETARGET, STOP
from lift_kinematics.plan.placed import PlacedJourney
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
import numpy as np
import pytest
from support.constants import NS
from support.constants import SEVEN_FLOORS

T0 = 500 * NS
RATINGS = LiftLimits(2.5, 1.0, 2.0)


def test_kind_codes_are_the_message_constants():
    """KIND_CODES repeat Journey.msg's constants, and no kind is 0 (a default message)."""
    assert KIND_CODES == {kind: getattr(JourneyMsg, kind.upper())
                          for kind in (JOURNEY, GOAL, RETARGET, CANCEL, STOP)}
    assert 0 not in KIND_NAMES and len(KIND_NAMES) == 5


def _rest(position):
    return MotionState(position, 0.0, 0.0)


def _state(car, now_ns):
    r = car.reference(now_ns)
    return MotionState(r.position, r.velocity, r.acceleration)


def _drive():
    """Run every kind of motion on a car; return [(announcement, expected fields, segment)].

    The expected fields are planned here from the car's reference at each start instant.
    """
    car = Car(SEVEN_FLOORS, RATINGS, 0.0)
    out = []

    def begun(expected):
        s = car.segment
        out.append((announce(s.motion_id, s.kind, s.goal_floor, s.start_ns, s.motion), expected,
                    s))

    # A plan_journey journey of 4.5 m from rest at G.
    journey = plan_journey(4.5, RATINGS)
    car.start_journey(journey, T0)
    begun(dict(kind=JOURNEY, goal_floor='', start=_rest(0.0), target=4.5, distance=4.5,
               condition=journey.condition, duration=journey.duration,
               peaks=(journey.peak_velocity, journey.peak_acceleration),
               switch_times=journey.switch_times.tolist()))
    # A goal from rest at floor 1 (4.5 m) to floor 5: Peters' journey of 14 m.
    t = T0 + 20 * NS
    car.go_to_floor('up', '5', t)
    up = plan_journey(18.5 - 4.5, RATINGS)
    begun(dict(kind=GOAL, goal_floor='5', start=_rest(4.5), target=18.5, distance=14.0,
               condition=up.condition, duration=up.duration,
               peaks=(up.peak_velocity, up.peak_acceleration),
               switch_times=up.switch_times.tolist()))
    # Re-target ahead (to 4), then behind (to 2): a reversal, at cruise.
    for floor, after_s in (('4', 3.0), ('2', 1.0)):  # at 8.25 m, then at 10.75 m
        t += round(after_s * NS)
        state = _state(car, t)
        car.go_to_floor(floor, floor, t)
        move = plan_move(state, SEVEN_FLOORS.height(floor), RATINGS)
        begun(dict(kind=RETARGET, goal_floor=floor, start=state, target=SEVEN_FLOORS.height(floor),
                   distance=SEVEN_FLOORS.height(floor) - state.position, condition='',
                   duration=move.duration, peaks=(0.0, 0.0),
                   switch_times=move.switch_times.tolist()))
    # Cancel a little later: to the next stoppable floor, under the goal's limits.
    t += round(1.5 * NS)
    state = _state(car, t)
    stoppable = car.next_stoppable_floor(t)
    assert car.cancel('2', t)
    move = plan_move(state, SEVEN_FLOORS.height(stoppable), RATINGS)
    begun(dict(kind=CANCEL, goal_floor=stoppable, start=state,
               target=SEVEN_FLOORS.height(stoppable),
               distance=SEVEN_FLOORS.height(stoppable) - state.position, condition='',
               duration=move.duration, peaks=(0.0, 0.0), switch_times=move.switch_times.tolist()))
    # A new goal once at rest, then ~/stop while it moves.
    t += round(move.duration * NS) + NS
    car.go_to_floor('down', 'B1', t)
    t += 4 * NS
    state = _state(car, t)
    car.stop(t)
    stop = plan_stop(state, RATINGS)
    begun(dict(kind=STOP, goal_floor='', start=state, target=stop.end_position,
               distance=stop.end_position - state.position, condition='',
               duration=stop.duration, peaks=(0.0, 0.0), switch_times=stop.switch_times.tolist()))
    return out


@pytest.fixture(scope='module')
def driven():
    return _drive()


def test_every_kind_is_announced_as_planned_from_its_start(driven):
    """Kind, floor, exact start state, target, distance, limits, condition, peaks, times."""
    announced = driven
    kinds = [a.kind for a, _, _ in announced]
    assert kinds == [JOURNEY, GOAL, RETARGET, RETARGET, CANCEL, STOP]
    assert [a.motion_id for a, _, _ in announced] == [1, 2, 3, 4, 5, 7]  # 6: the goal at rest
    for a, want, _ in announced:
        got = dict(kind=a.kind, goal_floor=a.goal_floor, start=a.start, target=a.target,
                   distance=a.distance, condition=a.condition, duration=a.duration,
                   peaks=(a.peak_velocity, a.peak_acceleration),
                   switch_times=list(a.switch_times))
        assert got == want, a.kind
        assert a.limits == RATINGS and a.switch_times[-1] == a.duration
    retarget_behind = announced[3][0]
    assert retarget_behind.start.velocity > 0.0 > retarget_behind.distance  # a reversal


def test_rebuilt_motion_gives_the_cars_reference_exactly(driven):
    """From the announcement alone: J, A, V, position, distance equal the car's at every ns."""
    for a, _, segment in driven:
        motion = rebuild(a.kind, a.start, a.target, a.distance, a.limits)
        again = announce(a.motion_id, a.kind, a.goal_floor, a.start_ns, motion)
        assert again == a, a.kind
        t_ns = np.unique(np.linspace(0, round(a.duration * NS) + NS, 997).astype(np.int64))
        values = motion.stream_values(t_ns * 1e-9)
        for k, tk in enumerate(t_ns):
            r = segment.reference(segment.start_ns + int(tk))
            assert (r.jerk, r.acceleration, r.velocity, r.position, r.distance) == tuple(
                float(v[k]) for v in values)


def test_each_motion_starts_at_the_state_of_the_one_before(driven):
    """state_at of motion k - 1 at motion k's start is k's announced start, exactly."""
    announced = driven
    motions = {a.motion_id: (a, rebuild(a.kind, a.start, a.target, a.distance, a.limits))
               for a, _, _ in announced}
    for motion_id in (2, 3, 4, 5):
        (before, motion), (after, _) = motions[motion_id - 1], motions[motion_id]
        t = (after.start_ns - before.start_ns) * 1e-9
        assert motion.state_at(t) == after.start, motion_id


def test_stream_values_of_a_journey_are_start_plus_d():
    """A placed Journey's positions are start + D(t), its distance D(t); a Motion's absolute."""
    journey = plan_journey(-3.0, RATINGS)
    t = np.array([0.0, 1.0, journey.duration])
    placed = PlacedJourney(journey, 10.0)
    j, a, v, position, distance = placed.stream_values(t)
    s = journey.sample(t)
    assert position.tolist() == (10.0 + s.position).tolist()
    assert distance.tolist() == s.position.tolist() and distance[-1] == -3.0
    assert placed.sample(t).position.tolist() == position.tolist()
    assert (j.tolist(), a.tolist(), v.tolist()) == (
        s.jerk.tolist(), s.acceleration.tolist(), s.velocity.tolist())
    assert placed.state_at(1.0) == MotionState(float(position[1]), float(v[1]), float(a[1]))
    assert placed.end_position == 7.0 and placed.state == MotionState(10.0, 0.0, 0.0)
    motion = plan_move(MotionState(10.0, -1.0, 0.0), 7.0, RATINGS)
    _, _, _, position, distance = motion.stream_values(t)
    assert position[0] == 10.0 and distance[0] == 0.0
    assert position[-1] == motion.sample(journey.duration).position
    assert distance.tolist() == (position - 10.0).tolist()


def test_a_motion_from_rest_follows_its_journey():
    """Motion.journey: plan_journey's Journey from rest, None from a moving state."""
    motion = plan_move(MotionState(4.5, 0.0, 0.0), 18.5, RATINGS)
    assert motion.journey == plan_journey(14.0, RATINGS)
    assert plan_move(MotionState(4.5, 1.0, 0.0), 18.5, RATINGS).journey is None


@pytest.mark.parametrize('kind, start, reason', [
    (JOURNEY, MotionState(0.0, 0.5, 0.0), 'a journey starts at rest, but start_velocity is 0.5'),
    (GOAL, MotionState(0.0, 0.0, -0.25), "start_acceleration -0.25 m/s^2"),
    ('lift', MotionState(0.0, 0.0, 0.0), "unknown kind of motion 'lift'"),
    (RETARGET, MotionState(0.0, 3.0, 0.0), 'velocity 3.0 m/s exceeds max_velocity 2.5 m/s'),
])
def test_rebuild_refuses_what_the_car_never_announces(kind, start, reason):
    with pytest.raises(ValueError) as error:
        rebuild(kind, start, 5.0, 5.0, RATINGS)
    assert reason in str(error.value)
