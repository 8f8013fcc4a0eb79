"""A goal is the car's from the instant the node answers "accepted", over DDS.

rclpy's ActionServer sends the "accepted" response before it calls the node's
handle_accepted_callback, in the same executor thread; the node takes the goal into the car
in its goal_callback, before that response, so whatever it answers after the response sees
the goal. The real node runs in this process (support/in_process.py) so that the thread
can be held up there: each round's first handle_accepted_callback starts LATE_S after the
response, as when the scheduler takes the thread away just then. Measured with the node
that took the goal in handle_accepted_callback: with the delay every round failed (10 of 10
of each kind below, 5 of 5 estimates); with no delay, a node process on the system clock
(0.3 s door), 5 rounds of 300 (door and estimate 1 of 100, goal 0 of 100, cancel 4 of 100);
the node now: 0 of 300 there, and none here.

Each round sends a goal to the floor the car rests at, door closed, with ``open_door`` (the
goal is active while the door opens) and, in the acceptance future's done-callback (the
instant the response is in), asks one of these, the node on a sim clock that stands still
while a round asks, so each answer depends on the order of the requests only, never on how
fast this process or the node runs:

- ``door``: ~/door (close): refused, "a goal to floor 'G' is active";
- ``goal``: a second goal to that floor, door closed: it preempts the first ("preempted by a
  goal to floor 'G'") and succeeds, the door closed again at that instant;
- ``cancel``: a cancel of the goal: accepted, the goal ends CANCELED at floor 'G'.

and, a node on the system clock, ~/estimate of that floor: the door open at the goal's own
instant, to the ns.
"""

from contextlib import contextmanager
import os
import time

from action_msgs.msg import GoalStatus
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.srv import EstimateArrival
import pytest
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool
from support.car_client import CarClient, door_log, TIMEOUT
from support.in_process import lift_in_process
from support.load_clients import stamp_ns
from support.nodes import report
from support.sim_clock import SimClock

NAMESPACE = f'/goal_window_{os.getpid()}'
DOOR_S = 0.1  # door_open_time and door_close_time (s of the sim clock): short rounds
# door_open_time of the node on the system clock (s): the estimate is asked while it opens.
OPENING_S = 1.0
LATE_S = 0.2  # how long after the response handle_accepted_callback starts (s, wall)
ROUNDS = 10  # of each kind
ESTIMATE_ROUNDS = 5
FLOOR = 'G'  # where the car rests (config/lift_kinematics.yaml's initial_floor)


@contextmanager
def _late_lift(context, namespace, door_open_s, **params):
    """Run the node in this process, its handle_accepted_callback LATE_S late for a round's goal.

    Only for the goal a round sends first (the one with ``open_door``), so that a second
    goal's callback can come before it. ``params``: more parameters (name: value).
    """
    with lift_in_process(context, namespace, [
            Parameter(name, value=value) for name, value in dict(
                door_open_time=door_open_s, door_close_time=DOOR_S, **params).items()]) as lift:
        server = lift.node._action_server
        accepted = server._handle_accepted_callback

        def late(goal_handle):
            if goal_handle.request.open_door:
                time.sleep(LATE_S)
            accepted(goal_handle)
        server._handle_accepted_callback = late
        yield lift


@pytest.fixture(scope='module')
def lift(rclpy_context):
    with _late_lift(rclpy_context, NAMESPACE, DOOR_S, use_sim_time=True) as lift:
        yield lift


@pytest.fixture(scope='module')
def car(ros_probe, lift):
    return CarClient(ros_probe, lift, SimClock(ros_probe))


@pytest.fixture(scope='module')
def door(ros_probe, lift):
    return ros_probe.client(SetBool, lift.topic('door'))


@pytest.fixture(scope='module')
def timed_lift(rclpy_context):
    with _late_lift(rclpy_context, f'{NAMESPACE}_timed', OPENING_S) as lift:
        yield lift


def _spin_until(car, predicate, what):
    """Spin until ``predicate()`` holds, the node's clock standing still."""
    assert car.probe.spin_until(predicate, TIMEOUT), what


def _run_until(car, predicate):
    """Run the node's clock on, in lockstep with its stream, until ``predicate()`` holds.

    A node on the system clock (no SimClock): spin until then.
    """
    if car.clock is None:
        _spin_until(car, predicate, 'not within TIMEOUT s')
    else:
        car.clock.advance_until(predicate, car.references, TIMEOUT)


def _send_then(car, then):
    """Send a goal to FLOOR with ``open_door``; call ``then(handle)`` as its acceptance comes.

    Return (the accepted handle, what ``then`` returned).
    """
    asked = {}

    def accepted(future):
        asked['handle'] = future.result()
        asked['then'] = then(asked['handle'])
    future = car.action.send_goal_async(GoToFloor.Goal(floor=FLOOR, open_door=True))
    future.add_done_callback(accepted)
    _spin_until(car, lambda: 'then' in asked, 'no goal response')
    assert asked['handle'].accepted
    return asked['handle'], asked['then']


def _result(car, handle):
    """Return a goal's result (status, result), the clock run on until it comes."""
    future = handle.get_result_async()
    _run_until(car, future.done)
    return future.result()


def _door(car):
    """Return the door's latest state said on ~/car_state (CLOSED before any change)."""
    log = door_log(car)
    return log[-1][1] if log else 'CLOSED'


def _closed(car, door):
    """Close the door with ~/door (no goal active), the clock run on until it is CLOSED."""
    _run_until(car, lambda: _door(car) in ('OPEN', 'CLOSED'))
    if _door(car) == 'OPEN':
        answer = car.probe.call(door, SetBool.Request(data=False))
        assert answer.success, answer.message
        _run_until(car, lambda: _door(car) == 'CLOSED')


def _ended(wrong, what, status, code, message):
    """Add to ``wrong`` unless goal ``what`` ended with status ``code`` and ``message``."""
    if (status.status, status.result.message) != (code, message):
        wrong.append(f'{what} ended {status.status}: {status.result.message!r}')


def _door_round(car, door):
    """Call ~/door the instant the goal is accepted; return what was wrong."""
    handle, call = _send_then(car, lambda handle: door.call_async(SetBool.Request(data=False)))
    _spin_until(car, call.done, 'no answer from ~/door')
    status = _result(car, handle)
    wrong = []
    answer = call.result()
    if answer.success or answer.message != f"door refused: a goal to floor '{FLOOR}' is active":
        wrong.append(f'~/door answered {answer.success}: {answer.message!r}')
    _ended(wrong, 'the goal', status, GoalStatus.STATUS_SUCCEEDED,
           f"the car is at floor '{FLOOR}', door open")
    _closed(car, door)
    return wrong


def _goal_round(car, door):
    """Send a second goal the instant the first is accepted; return what was wrong."""
    first, second = _send_then(car, lambda handle: car.action.send_goal_async(
        GoToFloor.Goal(floor=FLOOR)))
    _spin_until(car, second.done, 'no response to the second goal')
    first_status, second_status = _result(car, first), _result(car, second.result())
    wrong = []
    _ended(wrong, 'the first goal', first_status, GoalStatus.STATUS_ABORTED,
           f"preempted by a goal to floor '{FLOOR}'")
    # The door began to open at this instant of the standing clock: it is closed at once.
    _ended(wrong, 'the second goal', second_status, GoalStatus.STATUS_SUCCEEDED,
           f"the car is at floor '{FLOOR}'")
    _closed(car, door)
    return wrong


def _cancel_round(car, door):
    """Cancel the goal the instant it is accepted; return what was wrong."""
    handle, cancel = _send_then(car, lambda handle: handle.cancel_goal_async())
    _spin_until(car, cancel.done, 'no cancel response')
    status = _result(car, handle)
    wrong = []
    canceling = [bytes(info.goal_id.uuid) for info in cancel.result().goals_canceling]
    if canceling != [bytes(handle.goal_id.uuid)]:
        wrong.append(f'the cancel was rejected (code {cancel.result().return_code})')
    _ended(wrong, 'the goal', status, GoalStatus.STATUS_CANCELED, f"canceled at floor '{FLOOR}'")
    _closed(car, door)
    return wrong


ROUND_KINDS = {'door': _door_round, 'goal': _goal_round, 'cancel': _cancel_round}


@pytest.mark.parametrize('kind', list(ROUND_KINDS))
def test_what_the_node_answers_after_the_acceptance_sees_the_goal(car, door, kind, capsys):
    _closed(car, door)
    failed = {}
    for round_ in range(ROUNDS):
        wrong = ROUND_KINDS[kind](car, door)
        if wrong:
            failed[round_] = wrong
    report(capsys, f'goal window, {kind!r} rounds, handle_accepted_callback {LATE_S} s late: '
           f'{len(failed)} of {ROUNDS} failed')
    assert not failed, failed


def test_an_estimate_asked_after_the_acceptance_counts_the_goal(ros_probe, timed_lift, capsys):
    """~/estimate of the goal's floor: the door open at the goal's own OPEN instant, to the ns.

    On the system clock (an estimate asked at the goal's instant of a standing clock would be
    the same without the goal): a goal taken now continues the goal's opening door, so the
    estimate's door-open instant is the goal's, however much later it is asked; without the
    goal it would be LATE_S earlier (the door opening from the estimate's instant).
    """
    car = CarClient(ros_probe, timed_lift)
    door = ros_probe.client(SetBool, timed_lift.topic('door'))
    estimate = ros_probe.client(EstimateArrival, timed_lift.topic('estimate'))
    failed = {}
    for round_ in range(ESTIMATE_ROUNDS):
        seen = len(door_log(car))
        handle, call = _send_then(car, lambda handle: estimate.call_async(
            EstimateArrival.Request(floors=[FLOOR])))
        _spin_until(car, call.done, 'no answer from ~/estimate')
        wrong = []
        _ended(wrong, 'the goal', _result(car, handle), GoalStatus.STATUS_SUCCEEDED,
               f"the car is at floor '{FLOOR}', door open")
        _run_until(car, lambda: [s for _, s in door_log(car)[seen:]][:2] == ['OPENING', 'OPEN'])
        opened, answer = door_log(car)[seen + 1][0], call.result()
        assert answer.success and answer.error == [''], answer
        if stamp_ns(answer.door_open_stamp[0]) != opened:
            wrong.append(f'~/estimate: door open at {stamp_ns(answer.door_open_stamp[0])} ns, '
                         f"the goal's at {opened} ns")
        _closed(car, door)
        if wrong:
            failed[round_] = wrong
    report(capsys, f'goal window, estimate rounds, handle_accepted_callback {LATE_S} s late: '
           f'{len(failed)} of {ESTIMATE_ROUNDS} failed')
    assert not failed, failed
