"""The measured door lock (issue 26): the measured panels gate the car's starts.

The lock alone (its tolerance at the exact value and one ulp beyond, each panel, a missing
joint trusted as last measured, bad values), then the controller following a measured car
with a power door (test/support/controller_setup.py's MeasuredSetup on a hand-set clock): a
goal waits, resting, saying why in the car state's fault, while the measured door is not
locked, and starts at the exact instant the lock was taken; a lock taken before the door's
planned CLOSED keeps the planned start; a journey is refused while unlocked; measured states
without the door joints run the car on the commanded door.
"""

import math

from lift_kinematics import LiftLimits
from lift_kinematics.car.door import CLOSED, CLOSING
from lift_kinematics.car.door_lock import DoorLock
from lift_kinematics.car.door_motion import (
    DOOR_JOINTS, DOOR_LOCK_TOLERANCE, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK, DOOR_MAX_VELOCITY,
    DoorDrive, PanelDoor)
from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.car.rules import GOAL, Refused
import pytest
from support.controller_setup import beyond, started, TICK_NS

LEFT, RIGHT = DOOR_JOINTS['center']
UNLOCKED_TEXT = ('the measured door is not locked (lift_car_door_left 6.00 mm from closed; '
                 'door_lock_tolerance 5 mm): the car starts once it is')


def lock():
    return DoorLock(DOOR_JOINTS['center'], DOOR_LOCK_TOLERANCE)


def test_the_tolerance_is_the_parameter_default_and_validated():
    spec = PARAMETERS['door_lock_tolerance']
    assert spec.default == DOOR_LOCK_TOLERANCE == 0.005
    assert spec.refusal('door_lock_tolerance', 0.0)  # > 0
    assert spec.refusal('door_lock_tolerance', math.nan)
    assert spec.refusal('door_lock_tolerance', 0.005) == ''
    for bad in (0.0, -1.0, math.nan, math.inf, True):
        with pytest.raises(ValueError, match='door_lock_tolerance must be a finite number'):
            DoorLock(DOOR_JOINTS['side'], bad)


@pytest.mark.parametrize('travel', [DOOR_LOCK_TOLERANCE, -DOOR_LOCK_TOLERANCE, 0.0])
@pytest.mark.parametrize('joint', [LEFT, RIGHT])
def test_each_panel_within_the_tolerance_locks_one_ulp_beyond_does_not(joint, travel):
    door = lock()
    assert door.locked_since_ns == 0  # nothing measured: the commanded door is trusted
    door.take({joint: travel}, 10)
    assert door.locked_since_ns == 0 and door.refusal() == ''
    if travel == 0.0:
        return
    door.take({joint: beyond(travel)}, 20)
    assert door.locked_since_ns is None
    assert door.refusal().startswith(
        f'the measured door is not locked ({joint} {beyond(travel) * 1e3:.2f} mm from closed')
    door.take({joint: travel}, 30)
    assert door.locked_since_ns == 30  # locked again from then
    door.take({joint: 0.0}, 40)
    assert door.locked_since_ns == 30


def test_a_missing_joint_keeps_its_last_measurement_and_others_are_ignored():
    door = lock()
    door.take({LEFT: 0.006, RIGHT: 0.0, 'lift_car_joint': 3.0}, 10)
    assert door.refusal() == UNLOCKED_TEXT
    door.take({RIGHT: 0.0}, 20)  # the left panel not measured: as it was
    assert door.locked_since_ns is None
    door.take({}, 30)
    assert door.locked_since_ns is None
    door.take({LEFT: 0.001}, 40)
    assert door.locked_since_ns == 40


def test_a_travel_that_is_not_finite_is_refused_naming_the_joint_and_nothing_is_taken():
    door = lock()
    with pytest.raises(ValueError, match="measured door joint 'lift_car_door_right' travel "
                       'must be finite, got nan'):
        door.take({LEFT: 0.3, RIGHT: math.nan}, 10)
    assert door.locked_since_ns == 0


def with_power_door(s):
    """Give a MeasuredSetup's car a 0.8 m center power door, CLOSED, and its lock."""
    limits = LiftLimits(DOOR_MAX_VELOCITY, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK)
    with s.controller.lock:
        s.car.door = PanelDoor(DoorDrive(0.8, 'center', limits), 0)
        s.car.door_lock = lock()
    return s


def measure_door(s, left, right=0.0):
    s.controller.measured(s.reference().position, 0.0, s.now, {LEFT: left, RIGHT: right})


def test_a_goal_waits_at_rest_on_an_unlocked_door_and_starts_when_it_is_locked():
    s = with_power_door(started(0.0))
    measure_door(s, 0.006)
    with pytest.raises(Refused, match='the measured door is not locked'):
        s.controller.plan_journey(4.5, start=True)
    assert s.controller.accept_goal('g', '1') is None
    thread, _, outcome = s.follow('g')
    s.follower = lambda now_ns, reference: reference
    s.run(0.5)  # the follower's measurements carry no door joints: the panel stays open
    assert s.car.segment.motion is None and s.reference().position == 0.0
    assert s.said_fault() == UNLOCKED_TEXT
    waiting = s.car.feedback(s.now).remaining_time  # the motion's duration: it waits whole
    assert s.car.feedback(s.now + 123).remaining_time == waiting > 0.0
    lock_ns = s.now + 1234
    s.now = lock_ns
    measure_door(s, DOOR_LOCK_TOLERANCE, -DOOR_LOCK_TOLERANCE)  # locked, the exact value
    s.step()
    segment = s.car.segment
    assert segment.kind == GOAL and segment.start_ns == lock_ns
    assert s.reference(lock_ns).position == 0.0 and s.reference(lock_ns).velocity == 0.0
    assert s.listener.of('motion')[-1].start_ns == lock_ns
    s.run(0.1)
    assert s.said_fault() == ''
    s.run_until(lambda: outcome)
    thread.join()
    assert outcome[0].status.name == 'SUCCEEDED' and outcome[0].floor == '1'


def test_a_lock_taken_before_the_door_is_closed_keeps_the_planned_start():
    s = with_power_door(started(0.0))
    s.follower = lambda now_ns, reference: reference
    with s.controller.lock:
        s.car.door = s.car.door.open(s.now)
    s.run(6.0)  # the door is open
    measure_door(s, 0.4, 0.4)
    assert s.controller.accept_goal('g', '1') is None
    assert s.car.door.state(s.now) == CLOSING
    closed_ns = s.car.door.end_ns
    s.run(1.0)
    measure_door(s, 0.0, 0.0)  # the measured panels are closed before the commanded ones
    while s.now + TICK_NS < closed_ns:
        s.step()
    s.step()
    assert s.car.door.state(s.now) == CLOSED
    assert s.car.segment.kind == GOAL and s.car.segment.start_ns == closed_ns


def test_measured_states_without_door_joints_run_the_car_on_the_commanded_door():
    s = with_power_door(started(0.0))
    assert s.controller.accept_goal('g', '1') is None
    s.step()
    assert s.car.segment.kind == GOAL and s.car.segment.start_ns == s.now - TICK_NS
