"""The MuJoCo car's door panels (issue 26), in process: urdf/lift_car.urdf's center door.

The URDF's two door joints are found and driven by the car's law in both modes; the car's
mass stays the URDF's 1000 kg (the panels' 40 kg taken from the car body); a full opening
(the door motion's knots, or its velocity each 10 ms as the lift node sends it) puts each
panel within the stated bound of the closed form at every 10 ms, fully open at the end,
while the car holds still. Bounds (w = 30 rad/s, dt = 1 ms, the door's a = 0.1 m/s^2,
v = 0.3 m/s, h = 10 ms): trajectory a dt / w = 3.3e-6 m (stated 1e-5); velocity
h v / 2 + a / w^2 + a dt / w = 1.61 mm.
"""

from lift_kinematics import LiftLimits
from lift_kinematics.car.door_motion import (
    DOOR_MAX_ACCELERATION, DOOR_MAX_JERK, DOOR_MAX_VELOCITY, DoorDrive, PanelDoor)
from lift_kinematics.plan.knots import Knots, trajectory_knots
from lift_kinematics.sim.car import SimCar
import numpy as np
import pytest
from support.constants import REPO

URDF = (REPO / 'urdf' / 'lift_car.urdf').read_text()
LIMITS = LiftLimits(DOOR_MAX_VELOCITY, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK)
H_NS, W, DT = 10_000_000, 30.0, 1e-3
A, V = DOOR_MAX_ACCELERATION, DOOR_MAX_VELOCITY
BOUNDS = {'trajectory': 1e-5, 'velocity': H_NS * 1e-9 * V / 2 + A / W ** 2 + A * DT / W}


@pytest.mark.parametrize('command', ['trajectory', 'velocity'])
def test_the_panels_follow_a_door_motion_and_the_car_holds(command):
    car = SimCar(URDF, command=command)
    assert car.door_joints == ('lift_car_door_left', 'lift_car_door_right')
    assert car.mass == 1000.0
    door = PanelDoor(DoorDrive(0.8, 'center', LIMITS), 0).open(0)
    if command == 'trajectory':
        knots = trajectory_knots(door.motion)
        zeros = np.zeros_like(knots.position)
        car.set_trajectory(Knots(knots.time_ns, zeros, zeros, zeros), 0,
                           {name: knots for name in car.door_joints})
    errors = []
    while car.time_ns < door.end_ns + 10 * H_NS:
        if command == 'velocity':
            speed = door.panel(car.time_ns).velocity
            car.set_velocity(0.0, [speed, speed])
        car.advance(H_NS // car.step_ns)
        want = door.panel(car.time_ns).position
        errors.append(max(abs(p - want) for p in car.door_positions))
        assert abs(car.position) < 1e-9  # the car holds still
    print(f'{command}: worst panel error {max(errors) * 1e3:.4f} mm '
          f'(bound {BOUNDS[command] * 1e3:.4f} mm)')
    assert max(errors) <= BOUNDS[command]
    assert car.door_positions == pytest.approx([0.4, 0.4], abs=BOUNDS[command])


def test_bad_door_commands_are_refused_naming_them():
    car = SimCar(URDF, command='velocity')
    with pytest.raises(ValueError, match='1 door velocity commands for 2 door joints'):
        car.set_velocity(0.0, [0.1])
    with pytest.raises(ValueError, match='must be finite'):
        car.set_velocity(0.0, [0.1, float('nan')])
    car = SimCar(URDF)
    knots = trajectory_knots(PanelDoor(DoorDrive(0.8, 'center', LIMITS), 0).open(0).motion)
    with pytest.raises(ValueError, match="door joint 'lift_car_door_left' needs a point at "
                       'each time of the car'):
        car.set_trajectory(knots, 0, {'lift_car_door_left': Knots(
            knots.time_ns[:2], knots.position[:2], knots.velocity[:2],
            knots.acceleration[:2])})
