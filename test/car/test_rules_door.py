"""The car's door (issue 15, section 1), in process: the car's rules with the clock passed in.

The car moves only with its door CLOSED; a goal taken with the door not closed starts its
motion at the exact instant the door is CLOSED; ``open_door`` opens it at the instant of
arrival and the goal succeeds when it is OPEN; a stop never opens it. Door times 2.5 s to
open and 3.0 s to close (the defaults).
"""

import random

from lift_kinematics import LiftLimits, plan_journey, plan_move
from lift_kinematics.car.rules import (
    ABORTED, CANCELED, Car, GOAL, Refused, STOP, SUCCEEDED)
from lift_kinematics.car.door import CLOSED, CLOSING, Door, OPEN, OPENING, Transition
import pytest
from support.constants import NS
from support.constants import FIVE_FLOORS

T0 = 50 * NS
OPEN_NS, CLOSE_NS = 2_500_000_000, 3_000_000_000
RATINGS = LiftLimits(2.5, 1.0, 2.0)


def new_car(position=0.0):
    return Car(FIVE_FLOORS, RATINGS, position, Door(2.5, 3.0, 0))


def arrive_with_door_open(car, token, floor, now):
    """Send the car to ``floor`` with open_door; return (arrival ns, door open ns)."""
    assert car.go_to_floor(token, floor, now, open_door=True) is None
    end_ns = car.segment.end_ns()
    return end_ns, end_ns + OPEN_NS


def test_the_door_opens_at_the_instant_of_arrival_and_the_goal_succeeds_when_open():
    car = new_car()
    assert car.status(T0).door == CLOSED and car.door_transitions(T0) == []
    journey = plan_journey(8.0, RATINGS)
    assert car.go_to_floor('g', '2', T0, open_door=True) is None
    assert car.segment.start_ns == T0 and car.segment.kind == GOAL  # the door was closed
    end_ns = car.segment.end_ns()
    assert end_ns == T0 + round(journey.duration * NS)
    assert car.feedback(T0).remaining_time == journey.duration + 2.5
    assert car.status(end_ns - 1).door == CLOSED and car.moving(end_ns - 1)
    assert car.status(end_ns).door == OPENING and not car.moving(end_ns)
    assert car.goal_outcome('g', end_ns + OPEN_NS - 1) is None
    outcome = car.goal_outcome('g', end_ns + OPEN_NS)
    assert (outcome.status, outcome.floor, outcome.position) == (SUCCEEDED, '2', 8.0)
    assert outcome.message == "arrived at floor '2', door open"
    assert outcome.journey_time == (end_ns + OPEN_NS - T0) * 1e-9
    assert car.door_transitions(end_ns + OPEN_NS) == [
        Transition(end_ns, OPENING), Transition(end_ns + OPEN_NS, OPEN)]
    assert car.door_transitions(end_ns + OPEN_NS + NS) == []  # each said once
    assert car.status(end_ns + 100 * NS).door == OPEN  # it stays open


def test_a_goal_without_open_door_keeps_the_door_closed():
    car = new_car()
    car.go_to_floor('g', '1', T0)
    end_ns = car.segment.end_ns()
    outcome = car.goal_outcome('g', end_ns)
    assert outcome.status == SUCCEEDED and outcome.journey_time == car.segment.motion.duration
    assert car.status(end_ns + NS).door == CLOSED and car.door_transitions(end_ns + NS) == []


def test_a_goal_taken_with_the_door_open_starts_when_it_is_closed():
    car = new_car()
    _, open_ns = arrive_with_door_open(car, 'a', '2', T0)
    car.goal_outcome('a', open_ns)
    car.door_transitions(open_ns)
    t = open_ns + 5 * NS
    resting = car.segment
    assert car.go_to_floor('b', 'G', t) is None
    assert car.segment is resting and not car.moving(t + CLOSE_NS - 1)
    assert car.reference(t + CLOSE_NS - 1) == resting.reference(t + CLOSE_NS - 1)
    assert car.feedback(t).remaining_time == 3.0 + plan_journey(-8.0, RATINGS).duration
    with pytest.raises(Refused, match="a goal to floor 'G' waits for the door to close"):
        car.check_at_rest(t + NS)
    started = t + CLOSE_NS
    assert car.moving(started) and car.segment.start_ns == started
    assert car.segment.kind == GOAL and car.segment.motion_id == resting.motion_id + 1
    assert car.door_transitions(started) == [Transition(t, CLOSING), Transition(started, CLOSED)]
    outcome = car.goal_outcome('b', car.segment.end_ns())
    assert outcome.status == SUCCEEDED
    assert outcome.journey_time == 3.0 + car.segment.motion.duration


def test_a_door_reversed_while_opening_closes_in_the_fraction_of_its_time():
    """1.0 s into the 2.5 s opening the door is 0.4 open: CLOSED 0.4 * 3.0 s later."""
    car = new_car()
    end_ns, _ = arrive_with_door_open(car, 'a', '1', T0)
    t = end_ns + NS
    assert car.status(t).door == OPENING
    assert car.go_to_floor('b', '3', t) is None
    outcome = car.goal_outcome('a', t)
    assert outcome.status == ABORTED and "preempted by a goal to floor '3'" in outcome.message
    assert not car.moving(t + 1_200_000_000 - 1)
    assert car.moving(t + 1_200_000_000) and car.segment.start_ns == t + 1_200_000_000


def test_a_stop_never_opens_the_door_and_ends_a_goal_waiting_for_it():
    car = new_car()
    _, open_ns = arrive_with_door_open(car, 'a', '1', T0)
    car.goal_outcome('a', open_ns)
    t = open_ns + NS
    resting = car.segment
    car.go_to_floor('b', '3', t)
    summary = car.stop(t + NS)
    assert summary == 'the car is at rest at 4.5 m'
    outcome = car.goal_outcome('b', t + NS)
    assert (outcome.status, outcome.message) == (
        ABORTED, 'stopped by ~/stop while the goal waited for the door to close')
    assert car.status(t + NS).door == CLOSING  # it goes on closing
    later = t + 10 * NS
    assert car.segment is resting and not car.moving(later) and car.status(later).door == CLOSED


def test_a_stop_while_moving_keeps_the_door_closed():
    car = new_car()
    car.go_to_floor('g', '3', T0, open_door=True)
    t = T0 + 2 * NS
    car.stop(t)
    assert car.segment.kind == STOP
    end = car.segment.end_ns()
    assert car.goal_outcome('g', end).status == ABORTED
    assert car.status(end + 10 * NS).door == CLOSED and car.door_transitions(end + 10 * NS) == []


def test_a_cancel_while_the_goal_waits_for_the_door():
    car = new_car()
    _, open_ns = arrive_with_door_open(car, 'a', '1', T0)
    car.goal_outcome('a', open_ns)
    t = open_ns + NS
    car.go_to_floor('b', '3', t)
    assert car.cancel('b', t + NS)
    outcome = car.goal_outcome('b', t + NS)
    assert (outcome.status, outcome.floor, outcome.journey_time) == (CANCELED, '1', 1.0)
    assert not car.moving(t + 10 * NS)


def test_a_cancel_while_the_door_opens_on_arrival_ends_at_once():
    car = new_car()
    end_ns, _ = arrive_with_door_open(car, 'a', '1', T0)
    assert car.cancel('a', end_ns + NS)
    assert car.goal_outcome('a', end_ns + NS).status == CANCELED
    assert car.status(end_ns + OPEN_NS).door == OPEN


def test_journeys_and_rehomes_need_the_door_closed():
    car = new_car()
    car.set_door(True, T0)
    with pytest.raises(Refused, match='the door is OPENING: a journey starts only with the door'):
        car.start_journey(plan_journey(4.5, RATINGS), T0 + 1)
    with pytest.raises(Refused, match='the door is OPEN: the car is re-homed only'):
        car.rehome(4.5, T0 + OPEN_NS)
    car.set_door(False, T0 + OPEN_NS)
    car.start_journey(plan_journey(4.5, RATINGS), T0 + OPEN_NS + CLOSE_NS)


def test_the_door_service_rules():
    car = new_car(2.0)  # between floors
    with pytest.raises(Refused, match='the car is between floors, at 2.000 m$'):
        car.set_door(True, T0)
    car = new_car()
    assert car.set_door(True, T0) == ("door opening at floor 'G': open in 2.5 s (at t = "
                                      "52.500000000 s on the node's clock)")
    assert car.set_door(False, T0 + NS) == ("door closing at floor 'G': closed in 1.2 s (at t = "
                                            "52.200000000 s on the node's clock)")
    # Closing from 0.4 open takes 0.4 * 3.0 s.
    assert car.door.when_closed() == T0 + NS + 1_200_000_000
    # Asked again once it is so: said as it is, since when (not "closed in -0.8 s").
    assert car.set_door(False, T0 + 3 * NS) == ("door already closed at floor 'G' (since t = "
                                                "52.200000000 s on the node's clock)")
    assert car.set_door(False, T0 + NS + 1_200_000_000).startswith(
        "door closing at floor 'G': closed in 0.0 s")
    car.go_to_floor('g', '2', T0 + 5 * NS, open_door=True)
    with pytest.raises(Refused, match='the car is moving'):
        car.set_door(True, T0 + 6 * NS)
    end_ns = car.segment.end_ns()
    with pytest.raises(Refused, match="a goal to floor '2' is active"):
        car.set_door(False, end_ns + 1)


def test_a_goal_for_the_floor_the_car_rests_at():
    car = new_car()
    outcome = car.go_to_floor('here', 'G', T0)
    assert (outcome.status, outcome.message) == (SUCCEEDED, "the car is at floor 'G'")
    assert car.go_to_floor('open', 'G', T0, open_door=True) is None
    assert car.goal_outcome('open', T0 + OPEN_NS - 1) is None
    outcome = car.goal_outcome('open', T0 + OPEN_NS)
    assert (outcome.status, outcome.message, outcome.journey_time) == (
        SUCCEEDED, "the car is at floor 'G', door open", 2.5)
    assert car.go_to_floor('again', 'G', T0 + OPEN_NS, open_door=True).status == SUCCEEDED
    assert car.go_to_floor('shut', 'G', T0 + 4 * NS) is None  # closes it
    assert car.goal_outcome('shut', T0 + 7 * NS).journey_time == 3.0


def test_a_clock_that_goes_back_closes_the_door():
    car = new_car()
    car.set_door(True, T0)
    car.door_transitions(T0)
    car.clock_went_back(T0 + NS, 5 * NS)
    assert car.door_transitions(5 * NS) == [Transition(5 * NS, CLOSED)]
    assert car.status(5 * NS).door == CLOSED


def test_door_times_change_while_the_door_rests():
    car = new_car()
    car.set_door_times(1.0, 2.0, T0)
    car.set_door(True, T0)
    assert car.door.when_open() == T0 + NS
    with pytest.raises(Refused, match='the door is OPENING: door times change only'):
        car.set_door_times(2.0, 2.0, T0 + 1)
    car.set_door_times(2.0, 4.0, T0 + NS)  # open: the next close takes 4 s
    assert car.status(T0 + NS).door == OPEN
    car.set_door(False, T0 + NS)
    assert car.door.when_closed() == T0 + 5 * NS
    with pytest.raises(ValueError, match='door_open_time must be >= 0'):
        car.set_door_times(-1.0, 2.0, T0 + 6 * NS)


def test_the_door_is_never_open_while_the_reference_moves():
    """Random goals (with and without open_door), door calls, stops and cancels.

    Every transition is collected as the node would publish it; at every ms the car moves,
    the door, rebuilt from the transitions alone, is CLOSED.
    """
    rng = random.Random(15)
    opened = moved = 0
    for _ in range(20):
        car, now, log, moving = new_car(), T0, [], []
        for step in range(12):
            action = rng.choice(('goal', 'goal', 'goal', 'door', 'stop', 'cancel'))
            token = f'g{step}'
            if action == 'goal':
                car.go_to_floor(token, rng.choice(FIVE_FLOORS.names), now,
                                open_door=rng.random() < 0.6)
            elif action == 'door':
                try:
                    car.set_door(rng.random() < 0.5, now)
                except Refused:
                    pass
            elif action == 'stop':
                car.stop(now)
            else:
                car.cancel(f'g{step - 1}', now)
            later = now + rng.randrange(1, 9 * NS)
            for t in range(now, later, 1_000_000):
                log += car.door_transitions(t)
                if car.moving(t):
                    moving.append(t)
            now = later
        instants = [t.instant_ns for t in log]
        assert instants == sorted(instants)  # said in order
        for t in moving:
            before = [tr for tr in log if tr.instant_ns <= t]
            assert not before or before[-1].state == CLOSED, (t, before[-1])
        opened += sum(t.state == OPEN for t in log)
        moved += len(moving)
    assert opened > 20 and moved > 20_000  # the door opened often, and the car moved


def test_the_first_instant_at_rest_is_where_moving_ends():
    """Segment.end_ns: moving 1 ns before, at rest from it (as the stream decides)."""
    car = new_car()
    for floor in ('1', '2', '3', 'B1'):
        car.go_to_floor(floor, floor, car.segment.end_ns() + 7)
        end = car.segment.end_ns()
        assert car.moving(end - 1) and not car.moving(end)
        motion = plan_move(car.segment.start, FIVE_FLOORS.height(floor), RATINGS)
        assert (end - 1 - car.segment.start_ns) * 1e-9 < motion.duration <= \
            (end - car.segment.start_ns) * 1e-9


@pytest.mark.parametrize('after_ns', [1, OPEN_NS - 1])
def test_door_times_changed_just_after_an_open_door_arrival_are_refused_while_it_opens(after_ns):
    """Issue 21 item 2: the car settles (the door opens at the arrival) before the change."""
    car = new_car()
    arrival, door_open = arrive_with_door_open(car, 'g', '1', T0)
    with pytest.raises(Refused, match='the door is OPENING'):
        car.set_door_times(1.0, 3.0, arrival + after_ns)
    assert car.status(arrival + after_ns).door == OPENING
    assert car.goal_outcome('g', door_open).status == SUCCEEDED
    assert car.door.when_open() == door_open


def test_door_times_changed_once_an_open_door_arrival_is_open_apply_to_its_closing():
    car = new_car()
    arrival, door_open = arrive_with_door_open(car, 'g', '1', T0)
    car.set_door_times(2.5, 1.0, door_open)  # nothing settled since the goal was taken
    outcome = car.goal_outcome('g', door_open)
    assert outcome.status == SUCCEEDED and outcome.message == "arrived at floor '1', door open"
    assert car.status(door_open).door == OPEN
    car.set_door(False, door_open + 1)
    assert car.door.when_closed() == door_open + 1 + NS
