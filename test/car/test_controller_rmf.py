"""Open-RMF through the car's controller, in process (hand-set clock, no DDS).

A fleet adapter's session as RMF plays it: the boarding floor with the door open, re-sends
that change nothing, the target floor, the end of the session; a stop in the session holds
the lift until resume; goals, journeys and door calls refused while a session holds it; the
lift's state said within CAR_STATE_CHECK_NS of each change and at least every second.
"""

from lift_kinematics.car.rules import ABORTED
from lift_kinematics.car.controller import CAR_STATE_CHECK_NS, CAR_STATE_PERIOD_NS
from lift_kinematics.car.rmf_adapter import RmfAdapter
from lift_kinematics.car.rmf_session import (
    DOOR_CLOSED, DOOR_MOVING, DOOR_OPEN, MODE_AGV, MODE_EMERGENCY, MODE_HUMAN,
    Request, REQUEST_AGV_MODE, REQUEST_END_SESSION, SERVE)
import pytest
from support.controller_setup import Recorder, Setup, TICK_NS
from support.constants import NS
from support.constants import FIVE_FLOORS

ROBOT = 'fleet_a/robot_1'


class RmfRecorder(Recorder):
    def lift_state(self, lift, now_ns):
        self.events.append(('lift', (now_ns, lift)))


def rmf_setup():
    s = Setup()
    s.listener = RmfRecorder()
    s.controller._listener = s.listener
    s.controller.rmf = RmfAdapter('lift_1', FIVE_FLOORS.names)
    return s


def agv(floor, session=ROBOT):
    return Request('lift_1', session, REQUEST_AGV_MODE, floor, DOOR_OPEN)


def arrived(s, floor, session=ROBOT):
    """Return the fleet adapter's four-part condition on the latest LiftState."""
    lifts = s.listener.of('lift')
    if not lifts:
        return False
    lift = lifts[-1][1]
    return (lift.current_floor, lift.door_state, lift.session_id) == (floor, DOOR_OPEN, session)


def test_a_fleet_adapters_session_through_the_controller():
    s = rmf_setup()
    s.run(0.1)
    decision, reason = s.controller.rmf_request(agv('1'))
    assert (decision.action, decision.floor, reason) == (SERVE, '1', '')
    announced = len(s.listener.of('motion'))
    for _ in range(200):  # re-sent every second and on every LiftState: nothing changes
        s.run(0.1)
        s.controller.rmf_request(agv('1'))
        if arrived(s, '1'):
            break
    assert arrived(s, '1') and len(s.listener.of('motion')) == announced
    lift = s.listener.of('lift')[-1][1]
    assert (lift.current_mode, lift.destination_floor, lift.motion_state) == (MODE_AGV, '1', 0)
    # The goal and ~/door are refused while the session holds the lift.
    outcome = s.controller.accept_goal('g', '3')
    assert outcome.status == ABORTED and f"held by RMF session {ROBOT!r}" in outcome.message
    with pytest.raises(ValueError, match='held by RMF session'):
        s.controller.set_door(False)
    with pytest.raises(ValueError, match='held by RMF session'):
        s.controller.plan_journey(3.5, start=True)
    # The target floor: the door closes, the car goes, the door opens there.
    s.controller.rmf_request(agv('3'))
    for _ in range(200):
        s.run(0.1)
        s.controller.rmf_request(agv('3'))
        if arrived(s, '3'):
            break
    assert arrived(s, '3') and s.car.reference(s.now).position == 11.5
    decision, _ = s.controller.rmf_request(Request('lift_1', ROBOT, REQUEST_END_SESSION, '',
                                                   DOOR_CLOSED))
    s.run(0.1)
    lift = s.listener.of('lift')[-1][1]
    assert (lift.session_id, lift.current_mode, lift.door_state) == (
        '', MODE_HUMAN, DOOR_MOVING)
    s.run(3.0)
    assert s.listener.of('lift')[-1][1].door_state == DOOR_CLOSED


def test_lift_states_every_second_and_within_a_check_of_a_change():
    s = rmf_setup()
    s.run(2.5)
    said = [ns for ns, _ in s.listener.of('lift')]
    assert said[:3] == [s.now - 2490_000_000 + k * CAR_STATE_PERIOD_NS for k in range(3)]
    asked = s.now
    s.controller.rmf_request(agv('2'))
    s.run(0.1)
    first = next((ns, lift) for ns, lift in s.listener.of('lift') if lift.session_id)
    assert first[0] - asked <= CAR_STATE_CHECK_NS and first[1].destination_floor == '2'
    changes = [(ns, lift) for (ns, lift) in s.listener.of('lift')]
    for (_, before), (ns, after) in zip(changes, changes[1:]):
        assert before != after or ns - _ >= CAR_STATE_PERIOD_NS - TICK_NS


def test_each_door_transition_is_said_at_its_tick():
    """A door transition is a change of LiftState.door_state: said at the tick that sees it.

    (Not CAR_STATE_CHECK_NS later: the car state said at the transition re-arms that check.)
    """
    s = rmf_setup()
    s.controller.rmf_request(agv('1'))
    s.run(10.0)
    s.controller.rmf_request(Request('lift_1', ROBOT, REQUEST_END_SESSION, '', DOOR_CLOSED))
    s.run(4.0)
    ticks = [ns for ns, _ in s.listener.of('reference')]
    doors, last = [], 'CLOSED'
    for ns, status in s.listener.of('state'):
        if status.door != last:
            doors.append((ns, status.door))
            last = status.door
    assert [door for _, door in doors] == ['OPENING', 'OPEN', 'CLOSING', 'CLOSED']
    rmf = {'OPENING': DOOR_MOVING, 'OPEN': DOOR_OPEN, 'CLOSING': DOOR_MOVING,
           'CLOSED': DOOR_CLOSED}
    for instant, door in doors:
        said, lift = next((ns, lift) for ns, lift in s.listener.of('lift') if ns >= instant)
        assert said == min(t for t in ticks if t >= instant)
        assert lift.door_state == rmf[door]


def test_lift_states_at_least_every_second_off_the_checks_grid():
    """A change of the car that is none of the lift moves the check's grid: the period holds."""
    s = rmf_setup()
    s.controller.rmf_request(agv('G'))  # at G: the door opens, nothing moves
    s.run(5.0)
    for k in range(3):  # a refused goal re-checks the state at the next tick
        s.run(0.33)
        assert s.controller.accept_goal(('goal', k), '2').status == ABORTED
    s.run(3.0)
    said = [ns for ns, _ in s.listener.of('lift')]
    assert max(b - a for a, b in zip(said, said[1:])) == CAR_STATE_PERIOD_NS


def test_a_stop_in_a_session_holds_the_lift_until_resume():
    s = rmf_setup()
    s.controller.rmf_request(agv('3'))
    s.run(2.0)
    summary = s.controller.stop()
    assert f"RMF session {ROBOT!r} held until ~/resume" in summary
    assert s.listener.of('lift')[-1][1].current_mode == MODE_EMERGENCY
    s.run(5.0)
    at = s.car.reference(s.now).position
    for _ in range(3):  # re-sends are not served
        decision, _ = s.controller.rmf_request(agv('3'))
        assert decision.action == 'ignore'
    s.run(0.5)
    assert s.car.reference(s.now).position == at
    assert s.controller.resume().message.startswith(f'RMF session {ROBOT!r} resumed')
    decision, _ = s.controller.rmf_request(agv('3'))  # the re-send, served from where it is
    assert decision.action == SERVE and s.car.segment.start.position == at
    assert s.controller.resume().message == 'nothing to resume'


def test_requests_wait_for_the_clock():
    s = rmf_setup()
    s.now = 0
    decision, reason = s.controller.rmf_request(agv('1'))
    assert decision is None and 'the node clock is not running' in reason
    assert s.controller.rmf.session.holder == ''
    assert NS  # the building's clock starts later
