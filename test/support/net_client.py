"""Client processes for the tests across hosts (``python -m support.net_client MODE ...``).

Each runs in a host of :mod:`support.hosts` (``ip netns exec``), one rclpy context each, and
prints event lines and, last, one line ``result <JSON>`` for the test or benchmark to read.
Times are ``time.monotonic()`` s, the same clock in every namespace of the machine. Modes:

``plan``
    ``--calls`` ``~/plan_journey`` calls (the load clients' distances, in the shipped
    building, ``--samples`` samples each), each by the retry rule of docs/node.md: no answer
    within ``--timeout`` s, the same request is sent again, up to ``--tries`` sends, every
    second one from a new client; an answer to any send of the call is taken; ``--pause`` s
    between one call's answer and the next call; with ``--go-signal`` the first call waits
    for a SIGUSR1 after ``ready`` (the test sends it at the instant it chooses). After the
    last call it listens ``--linger`` s more, so that an answer that came twice is seen.
    Per call: tries, latency (first send to first answer), what is wrong with each answer
    received (``answer_problem``: '' = exact) and how many distinct answers came.
``goal``
    ``~/go_to_floor`` goals to ``--floors`` one after another: the goal sent again, with
    the same goal id, if not answered within ``--timeout`` s (every second send from a new
    client; a re-send answered "rejected" is one the node holds already); its result
    asked for (``get_result``) by the retry rule until it comes; ``--pause`` s after a
    goal's result before the next goal. Prints ``accepted <t>`` per goal; reports each
    result's fields, the times of its feedback, tries.
``fleet``
    an Open-RMF fleet adapter (docs/rmf.md): LiftRequest (REQUEST_AGV_MODE, DOOR_OPEN) of
    ``--session`` for lift ``--lift-name`` to ``--floors[0]`` on ``/lift_requests``, re-sent
    every second and on every LiftState, until a LiftState shows arrival (the lift, the
    floor, door OPEN, this session); prints ``granted <t>`` at the first LiftState of its
    session, ``arrived <t>``; then one END_SESSION, re-sent each second until a LiftState
    no longer names its session, or gives up after ``--duration`` s. Reports its sends, the
    times and the LiftStates it received (time, session_id, current_floor, door_state,
    motion_state).
``observe``
    for ``--duration`` s (or until SIGINT) records the receipt times of the node's
    ``~/car_state`` (with its fault, velocity, door state, with ``--lift-states`` the
    session of the LiftState last heard, its stamp in ns and motion state), of its
    ``~/reference`` (journey_id, time_from_start in ns, position, velocity, acceleration,
    the DDS sample's sequence number, its stamp in ns) and of ``--topic`` (joint states:
    the first joint's position and velocity, the stamp in ns; best effort, keep last 5, as
    the lift node reads a measured car: what it hears, not a repaired backlog; prints
    ``heard <t>`` at the first).
"""

import argparse
import json
import math
import signal
import sys
import time
import uuid

from support.load_clients import (
    answer_problem, LOAD_LIMITS, load_distance, planned, RosProcess)

SPIN_S = 0.01
MOVING = 0.5  # m/s: a goal's car counts as moving (the "moving" event) above this speed
# docs/node.md's retry rule of a client, the tests' and benchmarks' one copy of it: no
# answer within 3 s (--timeout), the same request again, up to TRIES sends on a network
# losing up to 20 %, LOSSY_TRIES up to 50 % with config/fastdds_lossy.xml in every process;
# each NEW_CLIENT_EVERY-th send (and each after as many more) from a new client (0: none).
TRIES = 6
LOSSY_TRIES = 16
NEW_CLIENT_EVERY = 2


def tries_for(percent):
    """Return the rule's sends on a network losing ``percent`` % (> 20: with the profile)."""
    return TRIES if percent <= 20 else LOSSY_TRIES


def _by_the_retry_rule(ros, client, new_client, send, more, timeout,
                       new_client_every=NEW_CLIENT_EVERY):
    """Send by docs/node.md's retry rule; return (last client, futures, first answered or None).

    ``send(client)`` sends once (a future); while ``more(sends so far)``: no answer within
    ``timeout`` s, send again, every second send from ``new_client()``; the earlier sends
    stay pending, an answer to any of them is taken.
    """
    futures = []
    while more(len(futures)):
        if new_client_every and futures and len(futures) % new_client_every == 0:
            client = new_client()
        futures.append(send(client))
        if _spin_until(ros, lambda: any(f.done() for f in futures), timeout):
            break
    return client, futures, next((f for f in futures if f.done()), None)


def _result(payload):
    print('result ' + json.dumps(payload), flush=True)


def _until_sigint():
    """Return a function that is true once SIGINT came (a flag: no KeyboardInterrupt)."""
    came = []
    signal.signal(signal.SIGINT, lambda *_: came.append(True))
    return lambda: bool(came)


def _ns(stamp):
    """Return a builtin_interfaces/Time ``stamp`` in whole ns."""
    return stamp.sec * 10**9 + stamp.nanosec


def _spin_until(ros, predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        ros.executor.spin_once(timeout_sec=SPIN_S)
    return predicate()


def plan_main(args):
    """Mode ``plan``."""
    from lift_kinematics_interfaces.srv import PlanJourney
    ros = RosProcess('net_plan')
    client = ros.plan_client(args.node, args.discovery_timeout)
    go = []
    if args.go_signal:
        signal.signal(signal.SIGUSR1, lambda *_: go.append(time.monotonic()))
    print(f'ready {time.monotonic()}', flush=True)
    while args.go_signal and not go:
        ros.executor.spin_once(timeout_sec=SPIN_S)
    calls = []
    for index in range(args.calls):
        if index:
            time.sleep(args.pause)
        distance = load_distance(args.seed, index, room=(args.room_down, args.room_up))
        journey, period, expected = planned(distance, args.samples)
        request = PlanJourney.Request(distance=distance, sample_period=period, **LOAD_LIMITS)
        sent = time.monotonic()
        client, futures, answered = _by_the_retry_rule(
            ros, client, lambda: ros.plan_client(args.node, args.discovery_timeout),
            lambda c: c.call_async(request), lambda sends: sends < args.tries, args.timeout,
            args.new_client_every)
        calls.append({'distance': distance, 'tries': len(futures), 'futures': futures,
                      'sent': sent,
                      'journey': journey, 'expected': expected,
                      'latency_s': time.monotonic() - sent if answered else None})
    ros.executor.spin_once(timeout_sec=SPIN_S)
    end = time.monotonic() + args.linger
    while time.monotonic() < end:
        ros.executor.spin_once(timeout_sec=SPIN_S)
    report = []
    for call in calls:
        answers = [f.result() for f in call['futures'] if f.done()]
        distinct = {repr((a.success, a.condition, a.journey_time, list(a.position)))
                    for a in answers}
        report.append({'distance': call['distance'], 'tries': call['tries'],
                       'sent': call['sent'],
                       'latency_s': call['latency_s'], 'answers': len(answers),
                       'distinct': len(distinct),
                       'problems': [answer_problem(a, call['journey'], call['expected'])
                                    for a in answers]})
    _result({'calls': report})
    ros.close()


def goal_main(args):
    """Mode ``goal``.

    With ``--unmeasured-tries N``, a goal aborted at once because the node has not heard the
    measured car yet (NOT_MEASURED_YET: the far car's joint states are still being
    discovered) is sent again, 0.5 s later, up to N times; its record counts them.
    """
    from lift_kinematics.car.measured import NOT_MEASURED_YET
    from lift_kinematics_interfaces.action import GoToFloor
    ros = RosProcess('net_goal')
    action = _new_action_client(ros, args, args.discovery_timeout)
    if not action.server_is_ready():
        print('no ~/go_to_floor', file=sys.stderr)
        sys.exit(3)
    print(f'ready {time.monotonic()}', flush=True)
    goals = []
    for index, floor in enumerate(args.floors):
        if index:
            time.sleep(args.pause)
        for unmeasured in range(args.unmeasured_tries + 1):
            goal = _one_goal(ros, action, GoToFloor.Goal(floor=floor), args)
            result = goal.get('result')
            if not (result and not result['success']
                    and result['message'] == NOT_MEASURED_YET):
                break
            time.sleep(0.5)
        goals.append({**goal, 'unmeasured': unmeasured})
    _result({'goals': goals})
    ros.close()


def _new_action_client(ros, args, timeout=None):
    """Return a new ``~/go_to_floor`` client, once it found the server or after ``timeout`` s.

    ``timeout`` defaults to ``--timeout``: a re-send from it goes out even if not yet found.
    """
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    action = ActionClient(ros.node, GoToFloor, f'{args.node}/go_to_floor')
    _spin_until(ros, action.server_is_ready, args.timeout if timeout is None else timeout)
    return action


def _one_goal(ros, action, request, args):
    """Send ``request`` (retrying as the rule says) and ask for its result; return its record.

    Prints ``accepted`` once it is, and ``moving`` at its first feedback faster than MOVING.
    """
    feedback = []

    def heard(message):
        now = time.monotonic()
        if abs(message.feedback.velocity) > MOVING and not any(
                abs(v) > MOVING for _, _, v in feedback):
            print(f'moving {now}', flush=True)
        feedback.append((now, message.feedback.position, message.feedback.velocity))

    # Every send carries the same goal id (docs/node.md's rule for goals): the node accepts
    # every goal, so a re-send it answers "rejected" is one whose id it holds already (rclpy
    # refuses a known id): the goal is the node's either way, and never runs twice.
    from unique_identifier_msgs.msg import UUID
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    sent = time.monotonic()
    _, futures, answered = _by_the_retry_rule(
        ros, action, lambda: _new_action_client(ros, args),
        lambda c: c.send_goal_async(request, feedback_callback=heard, goal_uuid=goal_id),
        lambda sends: sends < args.tries, args.timeout, args.new_client_every)
    sends, answer = len(futures), None if answered is None else answered.result()
    if answer is None or not (answer.accepted or sends > 1):
        return {'floor': request.floor, 'sends': sends, 'accepted': False}
    accepted = time.monotonic()
    print(f'accepted {accepted}', flush=True)
    asks, result = _ask_result(ros, goal_id, accepted, args)
    return {
        'floor': request.floor, 'sends': sends, 'accepted': True, 'sent': sent,
        'accepted_at': accepted, 'done_at': time.monotonic(), 'result_asks': asks,
        'feedback_times': [t for t, *_ in feedback],
        'result': None if result is None else {
            'status': result.status, 'success': result.result.success,
            'message': result.result.message, 'floor': result.result.floor,
            'position': result.result.position,
            'measured_position': result.result.measured_position,
            'journey_time': result.result.journey_time}}


def _ask_result(ros, goal_id, accepted, args):
    """Ask for goal ``goal_id``'s result by the retry rule; return (asks, the answer or None).

    The retry rule of docs/node.md, as for a service call: a ``get_result`` request each
    ``--timeout`` s without an answer (earlier ones kept pending, the first answer taken),
    every second one from a new client of the action's ``_action/get_result`` service (an
    old client can stop being answered after the node it called was killed), until
    ``--result-timeout`` s after acceptance.
    """
    from lift_kinematics_interfaces.action import GoToFloor
    service = GoToFloor.Impl.GetResultService
    name = f'{args.node}/go_to_floor/_action/get_result'
    request = service.Request(goal_id=goal_id)

    def new_client():  # found (or --timeout s) before it asks
        client = ros.node.create_client(service, name)
        _spin_until(ros, client.service_is_ready, args.timeout)
        return client
    _, futures, answered = _by_the_retry_rule(
        ros, new_client(), new_client, lambda c: c.call_async(request),
        lambda sends: time.monotonic() - accepted < args.result_timeout, args.timeout,
        args.new_client_every)
    return len(futures), None if answered is None else answered.result()


def fleet_main(args):
    """Mode ``fleet``."""
    from rmf_lift_msgs.msg import LiftRequest, LiftState
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    ros = RosProcess('net_fleet')
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    requests = ros.node.create_publisher(LiftRequest, '/lift_requests', reliable)
    request = LiftRequest(lift_name=args.lift_name, session_id=args.session,
                          destination_floor=args.floors[0],
                          request_type=LiftRequest.REQUEST_AGV_MODE,
                          door_state=LiftRequest.DOOR_OPEN)
    run = {'states': [], 'sends': 0, 'sent': -math.inf, 'granted_at': None,
           'arrived_at': None, 'released_at': None}

    def send():
        request.request_time = ros.node.get_clock().now().to_msg()
        requests.publish(request)
        run['sends'] += 1
        run['sent'] = time.monotonic()

    def on_state(state):
        now = time.monotonic()
        if state.lift_name != args.lift_name:
            return
        run['states'].append((now, state.session_id, state.current_floor, state.door_state,
                              state.motion_state))
        mine = state.session_id == args.session
        if mine and run['granted_at'] is None:
            run['granted_at'] = now
            print(f'granted {now}', flush=True)
        if run['arrived_at'] is None and mine and (
                state.current_floor, state.door_state) == (args.floors[0],
                                                           LiftState.DOOR_OPEN):
            run['arrived_at'] = now
            print(f'arrived {now}', flush=True)
            request.request_type = LiftRequest.REQUEST_END_SESSION
        elif run['arrived_at'] is not None and not mine and run['released_at'] is None:
            run['released_at'] = now
        if run['released_at'] is None:
            send()  # RMF re-sends on every LiftState
    ros.node.create_subscription(LiftState, '/lift_states', on_state, reliable)
    stopped = _until_sigint()
    print(f'ready {time.monotonic()}', flush=True)
    end = time.monotonic() + args.duration
    while run['released_at'] is None and not stopped() and time.monotonic() < end:
        if time.monotonic() - run['sent'] >= 1.0:  # and every second
            send()
        ros.executor.spin_once(timeout_sec=SPIN_S)
    _result({key: value for key, value in run.items() if key != 'sent'})
    ros.close()


def observe_main(args):
    """Mode ``observe``."""
    from lift_kinematics_interfaces.msg import CarState, LiftReference
    from sensor_msgs.msg import JointState
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    ros = RosProcess('net_observe')
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    seen = {'car_state': [], 'reference': [], 'joint_states': []}
    session = ['']
    if args.lift_states:
        from rmf_lift_msgs.msg import LiftState
        ros.node.create_subscription(LiftState, '/lift_states', lambda m: session.__setitem__(
            0, m.session_id), reliable)
    ros.node.create_subscription(CarState, f'{args.node}/car_state', lambda m: seen[
        'car_state'].append((time.monotonic(), m.fault, m.velocity, m.door_state,
                             session[0], _ns(m.header.stamp), m.motion_state)), reliable)
    ros.node.create_subscription(LiftReference, f'{args.node}/reference', lambda m, info: seen[
        'reference'].append((time.monotonic(), m.journey_id, m.time_from_start.sec * 10**9
                             + m.time_from_start.nanosec, m.position, m.velocity,
                             m.acceleration, info['publication_sequence_number'],
                             _ns(m.header.stamp))), reliable)

    def joint_state(message):
        if not seen['joint_states']:
            print(f'heard {time.monotonic()}', flush=True)
        seen['joint_states'].append((time.monotonic(), message.position[0],
                                     message.velocity[0], _ns(message.header.stamp)))

    ros.node.create_subscription(JointState, args.topic, joint_state, QoSProfile(
        depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))  # as the node reads
    stopped = _until_sigint()
    print(f'ready {time.monotonic()}', flush=True)
    _spin_until(ros, stopped, args.duration)
    _result(seen)
    ros.close()


def main(argv=None):
    """Parse the mode and its options; run it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('mode', choices=('plan', 'goal', 'fleet', 'observe'))
    parser.add_argument('--node', required=True, help="the lift node's full name")
    parser.add_argument('--discovery-timeout', type=float, default=60.0)
    parser.add_argument('--timeout', type=float, default=3.0, help='s before a retry')
    parser.add_argument('--tries', type=int, default=TRIES)
    parser.add_argument('--new-client-every', type=int, default=NEW_CLIENT_EVERY,
                        help='sends: each N-th send (N, 2N, ...) from a new client; 0: never')
    parser.add_argument('--calls', type=int, default=10)
    parser.add_argument('--samples', type=int, default=200)
    parser.add_argument('--seed', type=int, default=27)
    parser.add_argument('--room-down', type=float, default=-4.0, help='m, <= 0')
    parser.add_argument('--room-up', type=float, default=36.0, help='m, >= 0')
    parser.add_argument('--linger', type=float, default=3.0)
    parser.add_argument('--pause', type=float, default=0.0, help='s between calls (goal: goals)')
    parser.add_argument('--go-signal', action='store_true',
                        help='plan: the first call waits for a SIGUSR1')
    parser.add_argument('--floors', nargs='*', default=[])
    parser.add_argument('--result-timeout', type=float, default=60.0)
    parser.add_argument('--unmeasured-tries', type=int, default=0)
    parser.add_argument('--topic', default='/car/joint_states')
    parser.add_argument('--duration', type=float, default=10.0)
    parser.add_argument('--lift-name', default='lift_1')
    parser.add_argument('--session', default='fleet/robot')
    parser.add_argument('--lift-states', action='store_true')
    args = parser.parse_args(argv)
    modes = {'plan': plan_main, 'goal': goal_main, 'fleet': fleet_main,
             'observe': observe_main}
    modes[args.mode](args)


if __name__ == '__main__':
    main()
