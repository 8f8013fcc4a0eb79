"""The Open-RMF adapter on a bare car (lift_kinematics.car.rmf_adapter): plain values, no ROS."""

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car.rmf_adapter import LiftStatus, RmfAdapter
from lift_kinematics.car.rmf_session import (
    DOOR_CLOSED, DOOR_MOVING, DOOR_OPEN, IGNORE, MODE_AGV, MODE_EMERGENCY, MODE_HUMAN, RELEASE,
    Request, REQUEST_AGV_MODE, REQUEST_END_SESSION, SERVE)
from lift_kinematics.car.rules import Car
from support.constants import FIVE_FLOORS, NS

ROBOT = 'fleet_a/robot_1'
T0 = 100 * NS


def bare():
    """Return a car at rest at G (0 m) of the five floors and its adapter."""
    car = Car(FIVE_FLOORS, LiftLimits(2.5, 1.0, 2.0), 0.0)
    return car, RmfAdapter('lift_1', FIVE_FLOORS.names)


def test_the_lift_state_of_a_free_car_at_rest():
    car, rmf = bare()
    assert rmf.status(car, T0) == LiftStatus(
        lift_name='lift_1', available_floors=tuple(FIVE_FLOORS.names), current_floor='G',
        destination_floor='', door_state=DOOR_CLOSED, motion_state=0,
        available_modes=(MODE_HUMAN, MODE_AGV), current_mode=MODE_HUMAN, session_id='')
    assert rmf.held_by() == ''


def test_a_served_request_moves_the_car_and_the_end_of_session_closes_the_door():
    car, rmf = bare()
    answer = rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '1', DOOR_OPEN), T0)
    assert (answer.decision.action, answer.reason, answer.changed) == (SERVE, '', True)
    moving = rmf.status(car, T0 + NS)
    assert (moving.destination_floor, moving.motion_state, moving.current_mode,
            moving.session_id) == ('1', 1, MODE_AGV, ROBOT)
    assert rmf.held_by() == f'the lift is held by RMF session {ROBOT!r}'
    arrived_ns = car.segment.end_ns()
    opening = rmf.status(car, arrived_ns)
    assert (opening.current_floor, opening.door_state) == ('1', DOOR_MOVING)
    opened_ns = arrived_ns + round(car.door.open_time * NS)
    assert rmf.status(car, opened_ns).door_state == DOOR_OPEN
    again = rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '1', DOOR_OPEN),
                        opened_ns)
    assert (again.decision.action, again.changed) == (IGNORE, False)
    end = rmf.request(car, Request('lift_1', ROBOT, REQUEST_END_SESSION, '', DOOR_CLOSED),
                      opened_ns)
    assert (end.decision.action, end.reason) == (RELEASE, '')
    ended = rmf.status(car, opened_ns + 1)  # closing
    assert (ended.session_id, ended.current_mode, ended.door_state) == (
        '', MODE_HUMAN, DOOR_MOVING)


def test_a_stop_holds_the_session_until_resume():
    car, rmf = bare()
    assert rmf.stopped() == '' and rmf.resume() == (False, 'nothing to resume')
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '2', DOOR_OPEN), T0)
    assert rmf.stopped() == f'RMF session {ROBOT!r} held until ~/resume'
    assert rmf.status(car, T0 + NS).current_mode == MODE_EMERGENCY
    resumed = rmf.resume()
    assert resumed.resumed and resumed.message.startswith(f'RMF session {ROBOT!r} resumed')


def test_after_a_stop_in_emergency_mode_the_lift_has_no_destination():
    """RMF sees MODE_EMERGENCY and destination '' (the lift serves nothing), moving or not.

    Stopped on the way (the goal ends aborted), or at rest after the request was served (the
    goal succeeded: the session's floor was the destination until the stop).
    """
    for stop_s in (1, 60):
        car, rmf = bare()
        rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '2', DOOR_OPEN), T0)
        assert rmf.status(car, T0 + stop_s * NS).destination_floor == '2'
        assert car.moving(T0 + stop_s * NS) == (stop_s == 1)
        car.stop(T0 + stop_s * NS)
        rmf.stopped()
        state = rmf.status(car, T0 + (stop_s + 1) * NS)
        assert (state.current_mode, state.destination_floor) == (MODE_EMERGENCY, ''), stop_s


def end_session(session=ROBOT):
    return Request('lift_1', session, REQUEST_END_SESSION, '', DOOR_CLOSED)


def test_two_decisions_at_one_instant_have_their_own_goals():
    """Issue 21 item 6: the second preempts the first; END_SESSION still ends the second."""
    car, rmf = bare()
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '3', DOOR_OPEN), T0)
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '2', DOOR_OPEN), T0)
    assert rmf.status(car, T0).destination_floor == '2'
    assert car.goal_floor() == '2'  # the preempted goal's outcome is not taken for it
    rmf.request(car, end_session(), T0 + NS)
    assert car.goal_floor() == ''
    arrival = car.segment.end_ns()
    assert rmf.status(car, arrival + 10 * NS).door_state == DOOR_CLOSED  # no session: closed


def test_a_day_of_requests_keeps_no_outcomes():
    """Issue 21 item 7: 10,000 requests, each preempting the last, leave no outcome behind."""
    car, rmf = bare()
    for i in range(10_000):
        rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, ('1', '2')[i % 2],
                                 DOOR_OPEN), T0 + i * NS // 10)
        rmf.status(car, T0 + i * NS // 10)
    assert len(car._outcomes) == 0  # the car's own store: what leaked grew by one a request


def test_end_session_before_departure_cancels_the_departure():
    """Issue 21 item 8: the car waits for its door to close; END_SESSION: it stays, closed."""
    car, rmf = bare()
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, 'G', DOOR_OPEN), T0)
    opened = T0 + round(car.door.open_time * NS)
    assert rmf.status(car, opened).door_state == DOOR_OPEN
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '2', DOOR_OPEN), opened)
    end = rmf.request(car, end_session(), opened + NS)  # the door still closing
    assert (end.decision.action, end.reason) == (RELEASE, '')
    later = rmf.status(car, opened + 60 * NS)
    assert (later.current_floor, later.door_state, later.motion_state, later.session_id) == (
        'G', DOOR_CLOSED, 0, '')
    assert car.reference(opened + 60 * NS).position == 0.0 and car.goal_floor() == ''


def test_resume_without_an_emergency_changes_nothing():
    """Issue 21 item 8: the next re-send is not served again."""
    car, rmf = bare()
    rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '1', DOOR_OPEN), T0)
    segment = car.segment
    assert rmf.resume() == (False, 'nothing to resume')
    again = rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '1', DOOR_OPEN),
                        T0 + NS)
    assert again.decision.action == IGNORE and car.segment is segment


def test_a_request_the_car_refuses_is_tried_again_at_each_resend():
    """Issue 21 item 5: refused (the moving car cannot keep a lowered rating), then taken."""
    car, rmf = bare()
    car.go_to_floor('operator', '3', T0)
    car.ratings = LiftLimits(0.5, 1.0, 2.0)
    request = Request('lift_1', ROBOT, REQUEST_AGV_MODE, '1', DOOR_OPEN)
    first = rmf.request(car, request, T0 + 3 * NS)
    assert first.decision.action == SERVE and 'cannot keep these limits' in first.reason
    assert rmf.status(car, T0 + 3 * NS).destination_floor == '3'  # the car's, not the session's
    again = rmf.request(car, request, T0 + 4 * NS)  # still moving: refused again
    assert again.decision.action == SERVE and 'cannot keep these limits' in again.reason
    rest = car.segment.end_ns()
    served = rmf.request(car, request, rest)
    assert (served.decision.action, served.reason) == (SERVE, '')
    assert car.goal_floor() == '1' and rmf.status(car, rest).destination_floor == '1'
    assert rmf.request(car, request, rest + 1).decision.action == IGNORE  # taken: re-sends


def test_a_session_goal_ended_by_a_reset_is_tried_again():
    """Issue 21 item 5: a simulator reset mid-ride; the re-send is served from the rest."""
    car, rmf = bare()
    request = Request('lift_1', ROBOT, REQUEST_AGV_MODE, '3', DOOR_OPEN)
    rmf.request(car, request, T0)
    car.clock_went_back(T0 + 3 * NS, NS)
    assert rmf.status(car, NS).current_mode == MODE_AGV
    again = rmf.request(car, request, NS + 1)
    assert (again.decision.action, again.reason) == (SERVE, '') and car.goal_floor() == '3'


def test_a_four_jerk_car_serves_rmf_under_its_ratings():
    """The RMF lift of a car rated with four jerks (issue 24): its goal plans with them."""
    ratings = LiftLimits(2.5, 1.0, 2.0, jerk_start=0.5, jerk_end_accel=2.0,
                         jerk_start_decel=1.4, jerk_stop=0.8, max_deceleration=0.7)
    car = Car(FIVE_FLOORS, ratings, 0.0)
    rmf = RmfAdapter('lift_1', FIVE_FLOORS.names)
    answer = rmf.request(car, Request('lift_1', ROBOT, REQUEST_AGV_MODE, '2', DOOR_OPEN), T0)
    assert (answer.decision.action, answer.reason) == (SERVE, '')
    segment = car.segment
    assert segment.limits == ratings
    journey = plan_journey(FIVE_FLOORS.height('2'), ratings)
    assert segment.motion.duration == journey.duration
    assert segment.motion.switch_times.tolist() == journey.switch_times.tolist()
    # Halfway, the lift's state says it moves up to floor 2; at the end it is there.
    moving = rmf.status(car, segment.start_ns + round(0.5 * journey.duration * NS))
    assert (moving.destination_floor, moving.motion_state) == ('2', 1)
    arrived = rmf.status(car, segment.end_ns())
    assert (arrived.current_floor, arrived.door_state) == ('2', DOOR_MOVING)
