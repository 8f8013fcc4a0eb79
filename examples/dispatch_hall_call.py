"""Example: a hall call sent to the lift of a bank that arrives first (an example, not a product).

    python examples/dispatch_hall_call.py 5 /lift_1/lift_kinematics /lift_2/lift_kinematics

For the hall call at FLOOR it asks every lift's ``~/estimate`` when a goal taken now would
have that car at rest there with its door open, sends the ``~/go_to_floor`` goal
(``open_door``) to the car that is there first (the earliest ``door_open_stamp``: every
lift's clock is the same wall clock), waits for its result and prints one line per lift and
the choice. A lift that cannot serve the floor (its ``error``) or does not answer is left
out. Exit code 0 when the chosen car arrived.

Every request follows docs/node.md's retry rule: no answer within 3 s, the same request is
sent again, every second send from a new client, and the first answer to any send is taken;
up to ``--tries`` sends (6, for a network losing up to 20 % of its datagrams; 16 at up to
50 %, with config/fastdds_lossy.xml loaded in every process). The goal keeps one goal id over
its sends (a send answered "rejected" is one the node holds already), and its result is
asked for by the same rule until it comes.
"""

import argparse
import sys
import time
import uuid

RETRY_TIMEOUT_S = 3.0
TRIES = 6
NEW_CLIENT_EVERY = 2
READY_TIMEOUT_S = 10.0  # s: the longest wait for a new client to find its server
RESULT_TIMEOUT_S = 300.0  # s: the longest wait for the chosen goal's result


def wait(executor, predicate, timeout):
    """Spin ``executor`` until ``predicate()`` or ``timeout`` s passed; return ``predicate()``."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    return predicate()


def by_the_rule(executor, new_client, send, tries):
    """Send by the retry rule; return (the send's index, its future) of the first answer.

    ``new_client()`` makes a client (and waits until its server is found), ``send(client)``
    sends once and returns the future; earlier sends stay pending. (None, None) if none of
    ``tries`` sends is answered.
    """
    futures = []
    while len(futures) < tries:
        if len(futures) % NEW_CLIENT_EVERY == 0:
            client = new_client()
        futures.append(send(client))
        if wait(executor, lambda: any(f.done() for f in futures), RETRY_TIMEOUT_S):
            break
    return next(((k, f) for k, f in enumerate(futures) if f.done()), (None, None))


def estimate(node, executor, lift, floor, tries):
    """Return ``lift``'s (door_open_stamp in ns, door_open_time in s) at ``floor``, or why not."""
    from lift_kinematics_interfaces.srv import EstimateArrival

    def new_client():
        client = node.create_client(EstimateArrival, f'{lift}/estimate')
        wait(executor, client.service_is_ready, READY_TIMEOUT_S)
        return client
    request = EstimateArrival.Request(floors=[floor])
    _, answered = by_the_rule(executor, new_client, lambda c: c.call_async(request), tries)
    if answered is None:
        return f'no answer in {tries} sends'
    answer = answered.result()
    if not answer.success or answer.error[0]:
        return answer.message if not answer.success else answer.error[0]
    stamp = answer.door_open_stamp[0]
    return stamp.sec * 1_000_000_000 + stamp.nanosec, answer.door_open_time[0]


def send_goal(node, executor, lift, floor, tries):
    """Send ``lift`` the goal to ``floor`` with its door opening; return (result, why not)."""
    from action_msgs.msg import GoalStatus
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    from unique_identifier_msgs.msg import UUID
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    goal = GoToFloor.Goal(floor=floor, open_door=True)

    def new_action_client():
        action = ActionClient(node, GoToFloor, f'{lift}/go_to_floor')
        wait(executor, action.server_is_ready, READY_TIMEOUT_S)
        return action
    index, sent = by_the_rule(executor, new_action_client,
                              lambda action: action.send_goal_async(goal, goal_uuid=goal_id),
                              tries)
    if sent is None:
        return None, f'the goal had no answer in {tries} sends'
    # A re-send rejected is one whose goal id the node holds already (rclpy refuses a known
    # id): follow that id. The first send rejected is the node's refusal.
    if index == 0 and not sent.result().accepted:
        return None, 'the goal was rejected'
    service = GoToFloor.Impl.GetResultService

    def new_result_client():
        client = node.create_client(service, f'{lift}/go_to_floor/_action/get_result')
        wait(executor, client.service_is_ready, READY_TIMEOUT_S)
        return client
    request = service.Request(goal_id=goal_id)
    deadline = time.monotonic() + RESULT_TIMEOUT_S
    while time.monotonic() < deadline:  # asked again until it comes, as the goal runs
        _, answered = by_the_rule(executor, new_result_client,
                                  lambda c: c.call_async(request), tries)
        if answered is None:
            continue
        answer = answered.result()
        if answer.status == GoalStatus.STATUS_UNKNOWN:  # a node restarted since it took it
            return None, 'the node knows no such goal (restarted?): send a new one'
        return answer.result, ''
    return None, f'no result in {RESULT_TIMEOUT_S:g} s'


def main(argv=None):
    """Estimate on every lift, dispatch to the first, print; exit 0 if it arrived."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('floor', help="the hall call's floor (a name of the lifts' floors)")
    parser.add_argument('lifts', nargs='+', help="the lift nodes' full names")
    parser.add_argument('--tries', type=int, default=TRIES,
                        help='sends of each request by the retry rule (default %(default)s; '
                        '16 on a network losing up to 50 %% with config/fastdds_lossy.xml)')
    args = parser.parse_args(argv)
    if args.tries < 1:
        parser.error(f'--tries must be at least 1, got {args.tries}')
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    rclpy.init()
    node = rclpy.create_node('hall_call_dispatcher')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        offers = {}
        for lift in args.lifts:
            offer = estimate(node, executor, lift, args.floor, args.tries)
            if isinstance(offer, str):
                print(f'{lift}: left out: {offer}')
            else:
                offers[lift] = offer
                print(f'{lift}: door open at {args.floor} in {offer[1]:.3f} s')
        if not offers:
            print('no lift can serve the call')
            return 1
        chosen = min(offers, key=lambda lift: offers[lift][0])
        print(f'dispatched to {chosen}')
        result, why_not = send_goal(node, executor, chosen, args.floor, args.tries)
        print(f'{chosen}: {"arrived" if result and result.success else "did not arrive"}: '
              f'{result.message if result else why_not}')
        return 0 if result and result.success else 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
