"""lift_sim_node on the wall clock (``wall_clock``): stamps and trajectories on the system clock.

In process: the simulator node and a listener node in one rclpy context, the simulation
stepped by the test (:meth:`LiftSimNode.run_due`) between executor passes.
"""

import time

from lift_kinematics.ros.qos import TRAJECTORY_QOS
from lift_kinematics.ros.run import StartupRefused
from lift_kinematics.ros.topics import DEFAULT_JOINT_NAME
import pytest

NS = 1_000_000_000
STEP_S = 1.0  # s: the test trajectory's length
RISE = 0.1  # m: its rise, rest to rest
LEAD_NS = 100_000_000  # how far ahead of now the trajectory is stamped


def _sim(context, name, **params):
    from lift_kinematics.sim.node import LiftSimNode
    from rclpy.parameter import Parameter
    return LiftSimNode(context=context, namespace=f'/test_sim_wall_clock_{name}',
                       parameter_overrides=[Parameter(key, value=value)
                                            for key, value in params.items()])


@pytest.mark.parametrize('params, named', [({'lockstep': True}, 'lockstep'),
                                           ({'real_time_factor': 2.0}, 'real_time_factor 2')])
def test_wall_clock_refuses_another_pace(rclpy_context, params, named):
    """The wall clock is real time: lockstep or another real_time_factor is refused."""
    with pytest.raises(StartupRefused, match='wall_clock runs at real time') as refused:
        _sim(rclpy_context, 'refused', wall_clock=True, **params)
    assert named in str(refused.value)


def _point(t_ns, position):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectoryPoint
    sec, nanosec = divmod(t_ns, NS)
    return JointTrajectoryPoint(positions=[position], velocities=[0.0], accelerations=[0.0],
                                time_from_start=Duration(sec=sec, nanosec=nanosec))


class _WallSim:
    """lift_sim_node on the wall clock and a listener node, spun by one executor (in process).

    The listener records each joint state as (receipt, stamp, position, velocity) (ns, ns,
    m, m/s) and each /clock, and publishes trajectories to the simulator.
    """

    def __init__(self, context, name, **params):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
        self.sim = _sim(context, name, wall_clock=True, **params)
        self.listener = rclpy.create_node('listener', context=context,
                                          namespace=self.sim.get_namespace())
        self.states, self.clocks = [], []
        self.listener.create_subscription(JointState, 'joint_states', lambda m: self.states.append(
            (time.time_ns(), m.header.stamp.sec * NS + m.header.stamp.nanosec, m.position[0],
             m.velocity[0])), QoSProfile(depth=1000))
        self.listener.create_subscription(Clock, '/clock', self.clocks.append,
                                          QoSProfile(depth=10))
        self.trajectories = self.listener.create_publisher(
            JointTrajectory, 'lift_kinematics/joint_trajectory', TRAJECTORY_QOS)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.sim)
        self.executor.add_node(self.listener)

    def run_until(self, predicate, timeout_s=30.0):
        """Step the simulation and spin until ``predicate()`` holds (asserted)."""
        deadline = time.monotonic() + timeout_s
        while not predicate() and time.monotonic() < deadline:
            for _ in range(5):
                self.executor.spin_once(timeout_sec=0.0)
            time.sleep(min(self.sim.run_due(), 0.005))
        assert predicate(), f'{len(self.states)} joint states'

    def send_rise(self):
        """Send the test trajectory (RISE over STEP_S), stamped LEAD_NS ahead; return its stamp."""
        from trajectory_msgs.msg import JointTrajectory
        self.run_until(lambda: len(self.states) >= 20
                       and self.trajectories.get_subscription_count())
        start = self.states[-1][2]
        stamp_ns = time.time_ns() + LEAD_NS
        sec, nanosec = divmod(stamp_ns, NS)
        message = JointTrajectory(joint_names=[DEFAULT_JOINT_NAME], points=[
            _point(0, start), _point(round(STEP_S * NS), start + RISE)])
        message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
        self.trajectories.publish(message)
        return stamp_ns

    def close(self):
        self.executor.shutdown()
        self.listener.destroy_node()
        self.sim.destroy_node()


def test_wall_clock_stamps_and_trajectory(rclpy_context):
    """Joint states stamped on the system clock; no /clock; a trajectory's stamp read on it.

    The car rises RISE from the trajectory's stamp (not 57 years of sim time later).
    """
    started_ns = time.time_ns()
    run = _WallSim(rclpy_context, 'run')
    try:
        stamp_ns = run.send_rise()
        end_ns = stamp_ns + round(STEP_S * NS)
        run.run_until(lambda: run.states[-1][1] > end_ns + LEAD_NS)
    finally:
        run.close()
    received, stamps, positions, _ = (list(column) for column in zip(*run.states))
    # Each stamp lies between the start and its receipt (on the system clock, never ahead
    # of it), 10 ms apart (100 Hz).
    assert all(started_ns < s <= r for s, r in zip(stamps, received))
    assert {b - a for a, b in zip(stamps, stamps[1:])} == {NS // 100}
    assert run.clocks == []
    # The car rests until the trajectory's stamp, then rises RISE over STEP_S.
    before = [p for s, p in zip(stamps, positions) if s < stamp_ns]
    after = [p for s, p in zip(stamps, positions) if s > end_ns + LEAD_NS // 2]
    assert before and max(map(abs, before)) < 1e-6
    assert after and abs(after[-1] - RISE) < 1e-4


def test_wall_clock_reset(rclpy_context):
    """``~/reset`` mid-trajectory: the car at rest at initial_position, time 0 at the reset.

    The trajectory it followed is dropped (the car rests through its end), the joint states
    go on from the system clock at the reset (its first 10 ms on), no /clock.
    """
    from std_srvs.srv import Trigger
    initial = 2.0
    run = _WallSim(rclpy_context, 'reset', initial_position=initial)
    reset = run.listener.create_client(Trigger, run.sim.resolve_service_name('~/reset'))
    try:
        stamp_ns = run.send_rise()
        run.run_until(lambda: run.states[-1][1] > stamp_ns + round(STEP_S * NS) // 2)
        assert reset.wait_for_service(timeout_sec=10.0)
        called_ns, before = time.time_ns(), len(run.states)
        future = reset.call_async(Trigger.Request())
        run.run_until(future.done)
        answered_ns = time.time_ns()
        end_ns = stamp_ns + round(STEP_S * NS)
        run.run_until(lambda: run.states[-1][1] > end_ns + LEAD_NS)
    finally:
        run.close()
    assert (future.result().success, future.result().message) == (
        True, f'car at rest at {initial!r} m, time 0, commands dropped')
    moving = [p for _, s, p, _ in run.states[:before] if s > stamp_ns]
    assert moving and moving[-1] - initial > RISE / 4, 'not mid-way at the reset'
    after = [state for state in run.states[before:] if state[1] >= called_ns]
    received, stamps, positions, velocities = (list(column) for column in zip(*after))
    # Time 0 is the system clock at the reset (between the call and its answer): the first
    # state a period on, then 10 ms apart, each stamp before its receipt.
    assert called_ns + NS // 100 <= stamps[0] <= answered_ns + NS // 100
    assert {b - a for a, b in zip(stamps, stamps[1:])} == {NS // 100}
    assert all(s <= r for s, r in zip(stamps, received))
    # At rest at initial_position from the first state on, through the dropped trajectory's end.
    assert max(abs(p - initial) for p in positions) < 1e-6
    assert max(map(abs, velocities)) < 1e-4
    assert run.clocks == []
