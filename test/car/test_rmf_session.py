"""Tests of the lift's side of Open-RMF's protocol (lift_kinematics.car.rmf_session), no ROS."""

from lift_kinematics.car.rmf_session import (
    DOOR_CLOSED, DOOR_OPEN, IGNORE, LiftSession, MODE_AGV, MODE_EMERGENCY, MODE_HUMAN, RELEASE,
    Request, REQUEST_AGV_MODE, REQUEST_END_SESSION, REQUEST_HUMAN_MODE, SERVE)

FLOORS = ('B1', 'G', '1', '2')
ROBOT = 'fleet_a/robot_1'
OTHER = 'fleet_b/robot_7'


def agv(floor, session=ROBOT, door=DOOR_OPEN, lift='lift_1'):
    return Request(lift, session, REQUEST_AGV_MODE, floor, door)


def end(session=ROBOT, lift='lift_1'):
    return Request(lift, session, REQUEST_END_SESSION, '', DOOR_CLOSED)


def test_a_fleet_adapters_session():
    """Board at G, re-sends change nothing, then the target floor, then the end."""
    lift = LiftSession('lift_1', FLOORS)
    assert (lift.holder, lift.mode, lift.destination_floor) == ('', MODE_HUMAN, '')
    decision = lift.request(agv('G'))
    assert (decision.action, decision.floor, decision.open_door) == (SERVE, 'G', True)
    assert (lift.holder, lift.mode, lift.destination_floor) == (ROBOT, MODE_AGV, 'G')
    for _ in range(5):  # every second and on every LiftState
        assert lift.request(agv('G')).action == IGNORE
    decision = lift.request(agv('2'))
    assert (decision.action, decision.floor, decision.open_door) == (SERVE, '2', True)
    assert lift.destination_floor == '2'
    decision = lift.request(end())
    assert decision.action == RELEASE
    assert (lift.holder, lift.mode, lift.destination_floor) == ('', MODE_HUMAN, '')
    assert lift.request(end()).action == IGNORE  # once more: nothing to end


def test_door_closed_and_human_mode():
    lift = LiftSession('lift_1', FLOORS)
    decision = lift.request(Request('lift_1', ROBOT, REQUEST_HUMAN_MODE, '1', DOOR_CLOSED))
    assert (decision.action, decision.floor, decision.open_door) == (SERVE, '1', False)
    assert lift.mode == MODE_HUMAN and lift.holder == ROBOT
    # The same floor with the door open is another request: served.
    assert lift.request(Request('lift_1', ROBOT, REQUEST_HUMAN_MODE, '1', DOOR_OPEN)).open_door


def test_competing_sessions_first_after_the_release_wins():
    lift = LiftSession('lift_1', FLOORS)
    lift.request(agv('G'))
    decision = lift.request(agv('1', session=OTHER))
    assert decision.action == IGNORE and 'held by' in decision.reason
    assert lift.request(end(session=OTHER)).action == IGNORE  # not the holder's
    assert lift.holder == ROBOT
    lift.request(end())
    assert lift.request(agv('1', session=OTHER)).action == SERVE
    assert lift.holder == OTHER


def test_end_session_spam_while_free_and_other_lifts():
    lift = LiftSession('lift_1', FLOORS)
    for request in (end(session=''), end(session=ROBOT), agv('G', lift='lift_2'),
                    end(lift='lift_2')):
        assert lift.request(request) == (IGNORE, '', False, '', False)
    assert lift.holder == ''


def test_an_unknown_floor_grants_nothing_and_is_said_once_per_session_and_floor():
    lift = LiftSession('lift_1', FLOORS)
    first = lift.request(agv('L9'))
    assert (first.action, first.log) == (IGNORE, True) and "unknown floor 'L9'" in first.reason
    assert lift.holder == ''
    assert lift.request(agv('L9')).log is False
    assert lift.request(agv('L8')).log is True
    assert lift.request(agv('L9', session=OTHER)).log is True


def test_a_stop_in_a_session_holds_until_resumed():
    """MODE_EMERGENCY: re-sends are not served; after resume the re-send is served again."""
    lift = LiftSession('lift_1', FLOORS)
    lift.request(agv('2'))
    lift.stopped()
    assert lift.mode == MODE_EMERGENCY
    for _ in range(3):
        decision = lift.request(agv('2'))
        assert decision.action == IGNORE and '~/resume' in decision.reason
    assert lift.request(agv('1')).action == IGNORE
    assert lift.resume() is True and lift.mode == MODE_AGV
    decision = lift.request(agv('2'))
    assert (decision.action, decision.floor) == (SERVE, '2')
    assert lift.resume() is False  # nothing to resume


def test_a_stop_ended_by_the_holder_frees_the_lift():
    lift = LiftSession('lift_1', FLOORS)
    lift.request(agv('2'))
    lift.stopped()
    assert lift.request(end()).action == RELEASE
    assert (lift.mode, lift.holder, lift.emergency) == (MODE_HUMAN, '', False)
    assert lift.request(agv('1', session=OTHER)).action == SERVE


def test_a_stop_while_free_is_no_emergency():
    lift = LiftSession('lift_1', FLOORS)
    lift.stopped()
    assert lift.mode == MODE_HUMAN and lift.request(agv('1')).action == SERVE
