"""Example: a hall call sent to the lift of a bank that arrives first (an example, not a product).

    python examples/dispatch_hall_call.py 5 /lift_1/lift_kinematics /lift_2/lift_kinematics

For the hall call at FLOOR it asks every lift's ``~/estimate`` (retrying by docs/node.md's
rule: 3 s, up to 6 sends) when a goal taken now would have that car at rest there with its
door open, sends the ``~/go_to_floor`` goal (``open_door``) to the car that is there first
(the earliest ``door_open_stamp``: every lift's clock is the same wall clock), waits for its
result and prints one line per lift and the choice. A lift that cannot serve the floor (its
``error``) or does not answer is left out. Exit code 0 when the chosen car arrived.
"""

import argparse
import sys
import time

RETRY_TIMEOUT_S = 3.0
TRIES = 6


def wait(executor, predicate, timeout):
    """Spin ``executor`` until ``predicate()`` or ``timeout`` s passed; return ``predicate()``."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    return predicate()


def estimate(node, executor, lift, floor):
    """Return ``lift``'s (door_open_stamp in ns, door_open_time in s) at ``floor``, or why not."""
    from lift_kinematics_interfaces.srv import EstimateArrival
    client = node.create_client(EstimateArrival, f'{lift}/estimate')
    if not wait(executor, client.service_is_ready, 10.0):
        return f'no {lift}/estimate'
    request = EstimateArrival.Request(floors=[floor])
    futures = []
    while len(futures) < TRIES:
        futures.append(client.call_async(request))
        if wait(executor, lambda: any(f.done() for f in futures), RETRY_TIMEOUT_S):
            break
    answer = next((f.result() for f in futures if f.done()), None)
    if answer is None:
        return f'no answer in {TRIES} tries'
    if not answer.success or answer.error[0]:
        return answer.message if not answer.success else answer.error[0]
    stamp = answer.door_open_stamp[0]
    return stamp.sec * 1_000_000_000 + stamp.nanosec, answer.door_open_time[0]


def send_goal(node, executor, lift, floor):
    """Send ``lift`` the goal to ``floor`` with its door opening; return its result or None."""
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    action = ActionClient(node, GoToFloor, f'{lift}/go_to_floor')
    if not wait(executor, action.server_is_ready, 10.0):
        return None
    sent = action.send_goal_async(GoToFloor.Goal(floor=floor, open_door=True))
    if not wait(executor, sent.done, 10.0) or not sent.result().accepted:
        return None
    while True:  # the result is asked for again until it comes (docs/node.md)
        result = sent.result().get_result_async()
        if wait(executor, result.done, RETRY_TIMEOUT_S):
            return result.result().result


def main(argv=None):
    """Estimate on every lift, dispatch to the first, print; exit 0 if it arrived."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('floor', help="the hall call's floor (a name of the lifts' floors)")
    parser.add_argument('lifts', nargs='+', help="the lift nodes' full names")
    args = parser.parse_args(argv)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    rclpy.init()
    node = rclpy.create_node('hall_call_dispatcher')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        offers = {}
        for lift in args.lifts:
            offer = estimate(node, executor, lift, args.floor)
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
        result = send_goal(node, executor, chosen, args.floor)
        print(f'{chosen}: {"arrived" if result and result.success else "did not arrive"}: '
              f'{result.message if result else "no result"}')
        return 0 if result and result.success else 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
