"""The MuJoCo car on a compliant rope, and its accelerometer (lift_kinematics.sim), in process.

The rope's stiffness is E A / L, L = H - z from the machine at H down to the car: after a
stop the car rings at sqrt(k / m) / (2 pi) with k of that floor's rope length, which the
car's accelerometer shows. The formula's inputs are the URDF's mass read independently of
MuJoCo, the rope's E A and H; the frequency is measured from the zero crossings of the
accelerometer's z after the stop. No ROS.
"""

import math

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.sim.car import SimCar
import numpy as np
import pytest
from support.constants import REPO
from support.nodes import report

URDF = (REPO / 'urdf' / 'lift_car.urdf').read_text()
MASS, G = 1000.0, 9.81  # the car of urdf/lift_car.urdf (kg), MuJoCo's gravity (m/s^2)
H = 40.0  # m: the machine
BOTTOM, MIDDLE = -4.0, 11.5  # m: the floors B1 and 3 of config/lift_kinematics.yaml
# E A for a car ringing at 3 Hz at the bottom: k = m (2 pi 3)^2 with L = 44 m.
EA = MASS * (2 * math.pi * 3.0) ** 2 * (H - BOTTOM)
ZETA = 0.02  # light damping: many cycles to count
PAPER = LiftLimits(2.5, 1.0, 2.0)
SETTLE_S = 4.0  # simulated after the stop


def formula(floor):
    """Return sqrt(k / m) / (2 pi) in Hz, k = E A / (H - floor)."""
    return math.sqrt(EA / (H - floor) / MASS) / (2 * math.pi)


def ride(start, target, command='trajectory', **options):
    """Run the car from ``start`` to ``target`` (m) on the rope; return car, journey, IMU."""
    car = SimCar(URDF, command=command, initial_position=start, rope_stiffness=EA,
                 rope_damping=ZETA, machine_room_height=H, **options)
    journey = plan_journey(target - start, PAPER)
    end_steps = round((journey.duration + SETTLE_S) * 1000)
    if command == 'trajectory':
        car.set_trajectory(trajectory_knots(journey, start), 0)
        car.advance(end_steps)
    else:
        for tick in range(end_steps // 10):  # a lift node's 100 Hz velocity commands
            car.set_velocity(float(journey.sample(tick * 0.01).velocity))
            car.advance(10)
    t_ns, force = car.take_imu()
    return car, journey, t_ns * 1e-9, force


def ringing(t, z, since):
    """Return (frequency Hz, decay ratio of successive peaks) of ``z`` after ``since`` s."""
    after = t > since
    t, z = t[after], z[after]
    # Each zero crossing's instant by linear interpolation between the samples around it.
    k = np.nonzero(np.sign(z[:-1]) != np.sign(z[1:]))[0]
    crossings = t[k] - z[k] * (t[k + 1] - t[k]) / (z[k + 1] - z[k])
    frequency = (len(crossings) - 1) / 2 / (crossings[-1] - crossings[0])
    peaks = np.array([np.abs(z[a:b]).max() for a, b in zip(k[:-1], k[1:])])
    return frequency, float(np.median(peaks[2:] / peaks[:-2]))


@pytest.mark.parametrize('command', ['trajectory', 'velocity'])
@pytest.mark.parametrize('start, floor', [(8.0, BOTTOM), (0.0, MIDDLE)])
def test_the_car_rings_at_sqrt_k_over_m_of_its_floor(start, floor, command, capsys):
    car, journey, t, force = ride(start, floor, command)
    frequency, decay = ringing(t, force[:, 2] - G, journey.duration + 0.3)
    expected = formula(floor)
    report(capsys, f'rope, {command}, stop at {floor:g} m (L = {H - floor:g} m): rings at '
           f'{frequency:.4f} Hz, sqrt(k/m)/(2 pi) = {expected:.4f} Hz '
           f'({(frequency / expected - 1) * 100:+.2f} %), two-mass mode '
           f'{car.rope.coupled_frequency(floor):.4f} Hz')
    assert frequency == pytest.approx(expected, rel=0.02)
    assert car.rope.natural_frequency(floor) == pytest.approx(expected, rel=1e-12)
    # Successive peaks of one sign, a period apart: exp(-2 pi zeta / sqrt(1 - zeta^2)); the
    # drive's sheave loop adds a little damping of its own.
    assert math.exp(-2 * math.pi * ZETA) * 0.9 < decay < math.exp(-2 * math.pi * ZETA) * 1.01


def test_the_roped_car_levels_at_the_floor_and_lags_by_its_stretch():
    car, journey, t, force = ride(8.0, BOTTOM)
    assert abs(car.position - BOTTOM) < 1e-4  # ringing 4 s on, decayed to below 0.1 mm
    # On the deceleration's plateau the car hangs m a / k lower on the rope than at rest:
    # the accelerometer reads g + a on average, the acceleration it is driven with.
    t1, t2, _, _, t5, t6, _ = journey.switch_times
    plateau = (t > t5 + 0.1) & (t < t6)
    assert np.mean(force[plateau, 2]) == pytest.approx(G + PAPER.max_acceleration, abs=0.05)


def test_at_rest_the_accelerometer_reads_g_up_on_a_grid_of_steps():
    for stiffness in (0.0, EA):
        car = SimCar(URDF, rope_stiffness=stiffness, imu_rate=250.0)
        car.advance(1000)
        t_ns, force = car.take_imu()
        # The state at 1 s is taken by the step that starts there: not yet.
        assert t_ns.tolist() == list(range(4_000_000, 1_000_000_000, 4_000_000))
        np.testing.assert_allclose(force, [[0.0, 0.0, G]] * 249, atol=1e-9)
        assert car.take_imu()[0].size == 0  # taken once
    with pytest.raises(ValueError, match='whole number of physics steps'):
        SimCar(URDF, imu_rate=256.0)
    assert SimCar(URDF, imu_rate=0.0).imu.every == 0


def test_the_noise_has_its_density_and_repeats_after_a_reset():
    density = 0.002  # m/s^2/sqrt(Hz)
    car = SimCar(URDF, imu_rate=1000.0, imu_noise_density=density)
    car.advance(20000)
    _, first = car.take_imu()
    sigma = density * math.sqrt(1000.0)
    np.testing.assert_allclose(np.std(first, axis=0), sigma, rtol=0.03)
    np.testing.assert_allclose(np.mean(first, axis=0), [0, 0, G], atol=4 * sigma / 141)
    car.reset()
    car.advance(20000)
    assert np.array_equal(car.take_imu()[1], first)


def test_a_reset_hangs_the_car_at_rest_and_a_weak_drive_cannot_follow():
    car, journey, _, _ = ride(8.0, BOTTOM)
    car.reset()
    car.advance(500)
    _, force = car.take_imu()
    assert car.position == pytest.approx(8.0, abs=1e-9)
    np.testing.assert_allclose(force[:, 2], G, atol=1e-6)
    weak = MASS * (G + PAPER.max_acceleration / 2)  # holds the car, lifts it at a / 2 only
    car = SimCar(URDF, initial_position=BOTTOM, rope_stiffness=EA, machine_room_height=H,
                 force_limit=weak)
    journey = plan_journey(8.0, PAPER)
    car.set_trajectory(trajectory_knots(journey, BOTTOM), 0)
    t2 = journey.switch_times[1]
    car.advance(round(t2 * 1000))
    assert car.effort == weak
    # From rest at most a / 2 - (the sheave's share): behind the reference by at least
    # D(t2) - a t2^2 / 4 (the car at a / 2 the whole time).
    behind = car.reference(car.time_ns)[0][0] - car.position
    assert behind >= float(journey.sample(t2).position) - PAPER.max_acceleration * t2 ** 2 / 4


def test_a_rope_needs_a_machine_above_the_travel_and_a_fast_enough_physics():
    with pytest.raises(ValueError, match='above the joint'):
        SimCar(URDF, rope_stiffness=EA, machine_room_height=36.0)
    with pytest.raises(ValueError, match='physics_rate must be at least 600 Hz'):
        SimCar(URDF, rope_stiffness=EA, physics_rate=500.0)
    with pytest.raises(ValueError, match='rope_damping'):
        SimCar(URDF, rope_stiffness=EA, rope_damping=1.5)
