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


def test_wall_clock_stamps_and_trajectory(rclpy_context):
    """Joint states stamped on the system clock; no /clock; a trajectory's stamp read on it.

    The car rises RISE from the trajectory's stamp (not 57 years of sim time later).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    started_ns = time.time_ns()
    sim = _sim(rclpy_context, 'run', wall_clock=True)
    listener = rclpy.create_node('listener', context=rclpy_context,
                                 namespace=sim.get_namespace())
    states, clocks = [], []
    listener.create_subscription(JointState, 'joint_states', lambda m: states.append(
        (time.time_ns(), m.header.stamp.sec * NS + m.header.stamp.nanosec, m.position[0])),
        QoSProfile(depth=1000))
    listener.create_subscription(Clock, '/clock', clocks.append, QoSProfile(depth=10))
    trajectories = listener.create_publisher(JointTrajectory, 'lift_kinematics/joint_trajectory',
                                             TRAJECTORY_QOS)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(sim)
    executor.add_node(listener)
    try:
        def run_until(predicate, timeout_s=30.0):
            deadline = time.monotonic() + timeout_s
            while not predicate() and time.monotonic() < deadline:
                for _ in range(5):
                    executor.spin_once(timeout_sec=0.0)
                time.sleep(min(sim.run_due(), 0.005))
            assert predicate(), f'{len(states)} joint states'
        run_until(lambda: len(states) >= 20 and trajectories.get_subscription_count())
        stamp_ns = time.time_ns() + LEAD_NS
        sec, nanosec = divmod(stamp_ns, NS)
        message = JointTrajectory(joint_names=[DEFAULT_JOINT_NAME], points=[
            _point(0, 0.0), _point(round(STEP_S * NS), RISE)])
        message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
        trajectories.publish(message)
        end_ns = stamp_ns + round(STEP_S * NS)
        run_until(lambda: states[-1][1] > end_ns + LEAD_NS)
    finally:
        executor.shutdown()
        listener.destroy_node()
        sim.destroy_node()
    received, stamps, positions = (list(column) for column in zip(*states))
    # Each stamp lies between the start and its receipt (on the system clock, never ahead
    # of it), 10 ms apart (100 Hz).
    assert all(started_ns < s <= r for s, r in zip(stamps, received))
    assert {b - a for a, b in zip(stamps, stamps[1:])} == {NS // 100}
    assert clocks == []
    # The car rests until the trajectory's stamp, then rises RISE over STEP_S.
    before = [p for s, p in zip(stamps, positions) if s < stamp_ns]
    after = [p for s, p in zip(stamps, positions) if s > end_ns + LEAD_NS // 2]
    assert before and max(map(abs, before)) < 1e-6
    assert after and abs(after[-1] - RISE) < 1e-4
