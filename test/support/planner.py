"""``~/plan_journey`` calls and the reference stream of a running node, for the node tests."""

from lift_kinematics import plan_journey
from lift_kinematics.car.announcement import announced_limits
from lift_kinematics.ros.node import REFERENCE_QOS
from lift_kinematics_interfaces.srv import PlanJourney
from rclpy.qos import QoSProfile


# The test's subscriptions to the stream: as the node's REFERENCE_QOS (reliable, volatile) but
# with a deep history, so a busy test process does not lose set-points before it reads them.
STREAM_QOS = QoSProfile(depth=1000, reliability=REFERENCE_QOS.reliability,
                        durability=REFERENCE_QOS.durability)


def journey_of(message):
    """Plan, with the library, the journey a Journey message announces."""
    return plan_journey(message.distance, announced_limits(message))


class Planner:
    """Calls ``~/plan_journey`` of one node process."""

    def __init__(self, probe, node):
        """Create the client once the service is discovered and has answered a plan-only ping."""
        self.probe = probe
        self.client = probe.plan_client(node.topic('plan_journey'))

    def __call__(self, **fields):
        """Send a PlanJourney request with ``fields``; return the response."""
        return self.probe.call(self.client, PlanJourney.Request(**fields))
