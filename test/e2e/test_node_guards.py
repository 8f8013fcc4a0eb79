"""One bad callback never ends the node: a failure injected into each entry point.

The real node runs in this process (its executors in threads, as ``main`` runs them), so a
failure can be injected into the controller call behind each entry point: ~/plan_journey,
~/stop, the action's goal acceptance, cancel and execute callbacks, the parameter callback
and the stream's tick. Each must be answered as a failure with a message where the interface
has one, logged with its traceback, and leave the node serving and streaming. A stop whose
plan fails still stops the car (the controller's fall-backs), seen through ~/stop.
"""

import os

from support.car_client import CarClient
from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics_interfaces.srv import PlanJourney
import pytest
from rclpy.parameter import Parameter
from support.in_process import lift_in_process

NAMESPACE = f'/guards_{os.getpid()}'
RATINGS = LiftLimits(2.5, 1.0, 2.0)  # the default config's
INJECTED = "internal error: RuntimeError('injected')"  # the answer to the injected failure


@pytest.fixture(scope='module')
def lift(rclpy_context):
    """Run a LiftKinematicsNode in this process on the default config (floors B1 .. 10)."""
    with lift_in_process(rclpy_context, NAMESPACE) as lift:
        yield lift


@pytest.fixture(scope='module')
def car(ros_probe, lift):
    return CarClient(ros_probe, lift)


@pytest.fixture(scope='module')
def plan(ros_probe, lift):
    return ros_probe.plan_client(lift.topic('plan_journey'))


def _boom(*args, **kwargs):
    raise RuntimeError('injected')


def _assert_logged(lift, what):
    """Assert that the failure of ``what`` was logged once, with its traceback."""
    errors = [text for text in lift.log.errors() if text.startswith(f'{what} failed')]
    assert len(errors) == 1, lift.log.lines
    assert 'Traceback (most recent call last)' in errors[0]
    assert "RuntimeError: injected" in errors[0]
    lift.log.lines.clear()


def _assert_alive(ros_probe, car, plan):
    """Assert that the node still answers ~/plan_journey and still streams."""
    response = ros_probe.call(plan, PlanJourney.Request(distance=4.5))
    assert response.success, response.message
    assert response.journey_time == plan_journey(4.5, RATINGS).duration
    seen = len(car.references)
    ros_probe.wait_for_publisher(car.references, seen + 3)


def test_plan_journey(ros_probe, lift, car, plan, monkeypatch):
    monkeypatch.setattr(lift.node._controller, 'plan_journey', _boom)
    response = ros_probe.call(plan, PlanJourney.Request(distance=4.5))
    assert (response.success, response.message) == (False, INJECTED)
    _assert_logged(lift, 'plan_journey')
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_stop(ros_probe, lift, car, plan, monkeypatch):
    monkeypatch.setattr(lift.node._controller, 'stop', _boom)
    response = car.stop()
    assert (response.success, response.message) == (False, INJECTED)
    _assert_logged(lift, 'stop')
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_a_stop_whose_plan_fails_still_stops_the_car(ros_probe, lift, car, plan, monkeypatch):
    """The car's own stop raises: the controller stops under the goal's limits instead."""
    goal = car.send('5')
    car.wait_until(lambda r: r.velocity > 1.0, 'the car moves')
    real = lift.node._controller._car.stop
    monkeypatch.setattr(lift.node._controller._car, 'stop', lambda now_ns, limits=None: (
        _boom() if limits is None else real(now_ns, limits)))
    response = car.stop()
    assert response.success and 'stopping from' in response.message, response.message
    result = car.wait_result(goal).result
    assert not result.success and result.message.startswith('stopped by ~/stop')
    car.wait_until(lambda r: r.velocity == 0.0 and r.acceleration == 0.0, 'at rest')
    errors = lift.log.errors()
    assert len(errors) == 1 and errors[0].startswith('stop failed, falling back')
    lift.log.lines.clear()
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_accepting_a_goal(ros_probe, lift, car, plan, monkeypatch):
    monkeypatch.setattr(lift.node._controller, 'accept_goal', _boom)
    goal = car.send('3')
    result = car.wait_result(goal).result
    assert (result.success, result.message) == (False, INJECTED)
    _assert_logged(lift, 'accepting a goal')
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_canceling_a_goal(ros_probe, lift, car, plan, monkeypatch):
    goal = car.send('10')
    monkeypatch.setattr(lift.node._controller, 'cancel_goal', _boom)
    response = car.cancel(goal)
    assert list(response.goals_canceling) == []  # rejected
    _assert_logged(lift, 'canceling a goal')
    monkeypatch.undo()
    assert car.stop().success
    result = car.wait_result(goal).result
    assert result.message.startswith('stopped by ~/stop')
    _assert_alive(ros_probe, car, plan)


def test_a_goals_loop(ros_probe, lift, car, plan, monkeypatch):
    monkeypatch.setattr(lift.node._controller, 'follow_goal', _boom)
    goal = car.send('G')
    result = car.wait_result(goal).result
    assert (result.success, result.message) == (False, INJECTED)
    _assert_logged(lift, 'a goal')
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_setting_parameters(ros_probe, lift, car, plan, monkeypatch):
    monkeypatch.setattr(lift.node._controller, 'set_parameters', _boom)
    result, = lift.node.set_parameters([Parameter('max_velocity', value=2.0)])
    assert (result.successful, result.reason) == (False, INJECTED)
    assert lift.node.get_parameter('max_velocity').value == 2.5
    _assert_logged(lift, 'setting parameters')
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)


def test_the_stream_tick(ros_probe, lift, car, plan, monkeypatch):
    """Ticks that fail are logged once, until one succeeds, and the stream goes on."""
    failures = []
    real = lift.node._controller.tick

    def failing_tick():
        failures.append(1)
        if len(failures) <= 5:
            raise RuntimeError('injected')
        real()

    monkeypatch.setattr(lift.node._controller, 'tick', failing_tick)
    # (Not counted in references: some published before the patch may still be on the way.)
    assert ros_probe.spin_until(lambda: len(failures) >= 8, 10.0), f'{len(failures)} ticks'
    seen = len(car.references)
    ros_probe.wait_for_publisher(car.references, seen + 3)  # the stream goes on
    errors = [text for level, text in lift.log.lines if level == 'error']
    assert len(errors) == 1 and errors[0].startswith('stream tick failed')
    lift.log.lines.clear()
    monkeypatch.undo()
    _assert_alive(ros_probe, car, plan)
