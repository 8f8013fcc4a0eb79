"""The door lock through the real node, over DDS, in sim time (issue 26).

A node following a measured car (``measured_joint_states``) with a power door (a center
door, 0.4 m) reads the door joints in the measured joint states. The test owns /clock and
plays the car and its door: at each 10 ms step it publishes /clock = t, waits for the node's
~/reference stamped t, then publishes the measured state stamped t (the car where the
reference is, the panels where the test puts them). With the left panel measured 6 mm open
(door_lock_tolerance 5 mm): a ~/plan_journey start is refused with the lock's text; a goal
is accepted and waits, the car resting, no motion announced, the car state's fault saying
why; the measurement that puts the panels at the tolerance exactly (left +5 mm, right -5 mm)
locks the door, and the goal's motion starts at that measurement's instant to the ns (its
~/journey stamp) and arrives.
"""

from lift_kinematics.car.door_motion import DOOR_JOINTS, DOOR_LOCK_TOLERANCE
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState, Journey, LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
import pytest
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from support.car_client import DEEP, DEEP_JOURNEYS
from support.constants import CONFIG_VALUES as CONFIG
from support.constants import NS
from support.load_clients import stamp_ns
from support.sim_clock import SimClock, stamped_at

NAMESPACE = '/test_door_lock'
MEASURED = f'{NAMESPACE}/measured_states'
JOINT = CONFIG['joint_name']
LEFT, RIGHT = DOOR_JOINTS['center']
PARAMS = {'use_sim_time': True, 'measured_joint_states': MEASURED, 'door_width': 0.4,
          'door_type': 'center', 'door_max_velocity': 0.5, 'door_max_acceleration': 1.0,
          'door_max_jerk': 10.0, 'door_lock_tolerance': DOOR_LOCK_TOLERANCE}
UNLOCKED = ('the measured door is not locked (lift_car_door_left 6.00 mm from closed; '
            'door_lock_tolerance 5 mm): the car starts once it is')
T0 = 1000 * NS
WAIT_S = 10.0  # longest wait for the node (wall time)


class DoorRig:
    """The test's side: /clock, the measured car and panels, the clients, the streams."""

    def __init__(self, probe, node):
        self.probe = probe
        self.clock = SimClock(probe)
        self.measured = probe.node.create_publisher(JointState, MEASURED, 10)
        self.references = probe.subscribe(LiftReference, node.topic('reference'), DEEP)
        self.states = probe.subscribe(CarState, node.topic('car_state'), DEEP)
        self.journeys = probe.subscribe(Journey, node.topic('journey'), DEEP_JOURNEYS)
        self.action = ActionClient(probe.node, GoToFloor, node.topic('go_to_floor'))
        self.plan = probe.client(PlanJourney, node.topic('plan_journey'))
        assert probe.spin_until(self.action.server_is_ready, WAIT_S), 'no ~/go_to_floor'
        assert probe.spin_until(lambda: self.clock.publisher.get_subscription_count() > 0
                                and self.measured.get_subscription_count() > 0
                                and self.references.subscription.get_publisher_count() > 0,
                                WAIT_S), 'the node did not match the test'
        self.t_ns = T0
        self.panels = (0.0, 0.0)  # the measured (left, right) travel from closed, m

    def measure(self, position):
        """Publish the car at ``position`` (m) and the panels, stamped with the clock's now."""
        message = JointState(name=[JOINT, LEFT, RIGHT], position=[position, *self.panels],
                             velocity=[0.0, 0.0, 0.0])
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(self.t_ns, NS)
        self.measured.publish(message)

    def reference_at(self, t_ns):
        """Return the latest ~/reference stamped ``t_ns``, or None."""
        return stamped_at(self.references, t_ns)

    def step(self):
        """Move /clock on a step; once the node's set-point there came, measure; return it."""
        self.t_ns += SimClock.STEP_NS
        self.clock.tick(self.t_ns)
        t_ns = self.t_ns
        assert self.probe.spin_until(lambda: self.reference_at(t_ns) is not None, WAIT_S), \
            f'no set-point stamped {t_ns} ns'
        reference = self.reference_at(t_ns)
        self.measure(reference.position)
        return reference

    def start(self):
        """Run the clock until the node rests at the first measurement (at G, door closed)."""
        for _ in range(round(WAIT_S * NS / SimClock.STEP_NS)):
            self.t_ns += SimClock.STEP_NS
            self.clock.tick(self.t_ns)
            self.measure(0.0)
            t_ns = self.t_ns
            if self.probe.spin_until(lambda: self.reference_at(t_ns) is not None, 0.2):
                return
        raise AssertionError('the node did not stream after the first measurements')

    def state_since(self, t_ns):
        """Step until a ~/car_state stamped after ``t_ns`` came; return the latest."""
        for _ in range(round(2 * NS / SimClock.STEP_NS)):
            if self.states.messages and stamp_ns(self.states.messages[-1].header.stamp) > t_ns:
                return self.states.messages[-1]
            self.step()
        raise AssertionError(f'no car state stamped after {t_ns} ns')


@pytest.fixture(scope='module')
def rig(ros_probe, start_lift_node):
    node = start_lift_node('lift_kinematics', namespace=NAMESPACE, params=PARAMS)
    rig = DoorRig(ros_probe, node)
    rig.start()
    yield rig
    rig.clock.close()


def test_a_goal_waits_for_the_measured_lock_and_starts_the_instant_it_is_taken(rig):
    rig.step()
    rig.panels = (0.006, 0.0)  # the left panel 6 mm open: 1 mm beyond the tolerance
    opened_ns = rig.t_ns
    for _ in range(5):  # measured so at 5 steps: the node has it (topics are not ordered)
        rig.step()
    refused = rig.probe.call(rig.plan, PlanJourney.Request(distance=4.5, start=True))
    assert not refused.success and refused.message.endswith(UNLOCKED), refused.message
    sent = rig.action.send_goal_async(GoToFloor.Goal(floor='1'))
    assert rig.probe.spin_until(sent.done, WAIT_S) and sent.result().accepted
    accepted_ns = rig.t_ns
    result = sent.result().get_result_async()
    # It waits, resting, for half a second of the clock: no motion, the fault says why.
    waited = [rig.step() for _ in range(50)]
    assert all((r.journey_id, r.position, r.velocity, r.acceleration) == (0, 0.0, 0.0, 0.0)
               for r in waited)
    assert not rig.journeys.messages and not result.done()
    assert rig.state_since(accepted_ns).fault == UNLOCKED
    # The panels at the tolerance exactly, the left open, the right closed past 0: locked.
    rig.panels = (DOOR_LOCK_TOLERANCE, -DOOR_LOCK_TOLERANCE)
    rig.step()
    locked_ns = rig.t_ns  # the node clock's instant of the measurement that locked it
    rig.probe.spin_for(0.3)  # the node takes it before the next /clock (another topic)
    assert rig.reference_at(locked_ns).velocity == 0.0
    for _ in range(round(10 * NS / SimClock.STEP_NS)):
        if result.done():
            break
        rig.step()
    assert rig.probe.spin_until(result.done, WAIT_S), 'no result for the goal to 1'
    (journey,) = rig.journeys.messages
    assert stamp_ns(journey.header.stamp) == locked_ns > opened_ns
    assert (journey.goal_floor, journey.start_position, journey.start_velocity) == ('1', 0.0,
                                                                                    0.0)
    outcome = result.result().result
    assert outcome.success and outcome.floor == '1', outcome.message
    # Every set-point before the lock rests; the first that moves comes after it.
    moved = [r for r in rig.references.messages if r.velocity != 0.0]
    assert moved and stamp_ns(moved[0].header.stamp) > locked_ns
    assert all(r.velocity == 0.0 for r in rig.references.messages
               if stamp_ns(r.header.stamp) <= locked_ns)
    assert rig.state_since(rig.t_ns).fault == ''
