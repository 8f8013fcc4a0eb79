"""The MuJoCo car (lift_kinematics.sim.car) in process: both drive laws, a weak drive, reset.

The paper's example journey (d = 8 m under v = 2.5, a = 1, j = 2) is the reference; the car
is compared with the closed form at every physics step. No ROS.
"""


from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.sim.car import SimCar
from lift_kinematics.plan.knots import Knots, trajectory_knots
import numpy as np
import pytest
from support.nodes import report
from support.constants import REPO

URDF = (REPO / 'urdf' / 'lift_car.urdf').read_text()
PAPER = LiftLimits(2.5, 1.0, 2.0)
JOURNEY = plan_journey(8.0, PAPER)
# The car of urdf/lift_car.urdf, read independently of MuJoCo.
MASS, EFFORT, G = 1000.0, 20000.0, 9.81
COMMAND_PERIOD_NS = 10_000_000  # a lift node streaming at 100 Hz
SETTLE_NS = 2_000_000_000  # simulated after the journey's end


def run(car, command=None):
    """Step ``car`` past the journey's end; return times (ns), positions, efforts.

    ``command(car)`` is called every COMMAND_PERIOD_NS (velocity mode: the lift node's tick),
    and then the car is sampled at every step; without one, every COMMAND_PERIOD_NS.
    """
    end_ns = round(JOURNEY.duration * 1e9) + SETTLE_NS
    per_command = COMMAND_PERIOD_NS // car.step_ns
    chunk, chunks = (1, per_command) if command is not None else (per_command, 1)
    times, positions, efforts = [], [], []
    while car.time_ns < end_ns:
        if command is not None:
            command(car)
        for _ in range(chunks):
            car.advance(chunk)
            times.append(car.time_ns)
            positions.append(car.position)
            efforts.append(car.effort)
    return np.array(times), np.array(positions), np.array(efforts)


def errors(times, positions):
    """Return car minus the closed-form journey (m) at ``times`` (ns)."""
    return positions - JOURNEY.sample(times * 1e-9).position


def test_model_comes_from_the_urdf():
    car = SimCar(URDF)
    assert (car.mass, car.force_limit, car.gravity) == (MASS, EFFORT, G)
    assert (car.lower, car.upper) == (-4.0, 36.0)
    assert car.step_ns == 1_000_000 and car.time_ns == 0
    assert SimCar(URDF, force_limit=5000.0, physics_rate=2000.0).force_limit == 5000.0
    assert SimCar(URDF, physics_rate=2000.0).step_ns == 500_000


def test_trajectory_mode_tracks_the_paper_journey_under_a_millimetre(capsys):
    car = SimCar(URDF)
    assert car.set_trajectory(trajectory_knots(JOURNEY), 0) == trajectory_knots(
        JOURNEY).time_ns[-1]
    times, positions, efforts = run(car)
    error = errors(times, positions)
    worst = np.abs(error).max()
    report(capsys, f'sim_car trajectory mode: worst error {worst * 1e3:.4f} mm, levelling '
           f'{error[-1] * 1e3:.2e} mm, peak force {efforts.max():.0f} N')
    assert worst < 1e-4  # the issue asks for well under 1 mm
    assert abs(error[-1]) < 1e-9
    # The peak force is the feed-forward m (g + a) (the PD adds a few newtons).
    assert efforts.max() == pytest.approx(MASS * (G + PAPER.max_acceleration), rel=1e-3)


def test_velocity_mode_lags_by_the_command_hold(capsys):
    """Velocity commands held for T = 10 ms: the car follows the staircase of v(t_k).

    A staircase of a ramp from 0 to v falls behind the ramp by T v / 2 in position (its
    left Riemann sum), which the cruise keeps; the PI loop lags a / w^2 more while
    accelerating (w = 30 rad/s), and the deceleration's staircase gives the distance back.
    """
    car = SimCar(URDF, command='velocity')
    times, positions, _ = run(car, lambda c: c.set_velocity(
        float(JOURNEY.sample(c.time_ns * 1e-9).velocity)))
    error = errors(times, positions)
    worst = np.abs(error).max()
    hold_lag = COMMAND_PERIOD_NS * 1e-9 * PAPER.max_velocity / 2  # 12.5 mm
    loop_lag = PAPER.max_acceleration / 30.0 ** 2  # 1.1 mm
    t3, t4 = JOURNEY.switch_times[2:4]
    # The cruise (0.2 s), once the loop's lag has died away (5 time constants 1/w).
    cruise = (times * 1e-9 > t3 + 5 / 30.0) & (times * 1e-9 < t4)
    assert cruise.sum() > 10
    report(capsys, f'sim_car velocity mode: worst error {worst * 1e3:.2f} mm (bound '
           f'{(hold_lag + loop_lag) * 1e3:.2f} mm), in cruise {-error[cruise].mean() * 1e3:.3f} '
           f'mm behind, levelling {error[-1] * 1e3:.2e} mm')
    assert worst <= hold_lag + loop_lag
    np.testing.assert_allclose(-error[cruise], hold_lag, atol=1e-5)
    assert abs(error[-1]) < 1e-6


def test_velocity_mode_holds_the_car_at_rest():
    car = SimCar(URDF, command='velocity', initial_position=4.5)
    car.advance(5000)
    assert car.position == pytest.approx(4.5, abs=1e-12)
    assert car.effort == pytest.approx(MASS * G)


def test_a_drive_weaker_than_m_g_plus_a_cannot_track(capsys):
    limit = 0.95 * MASS * (G + PAPER.max_acceleration)
    car = SimCar(URDF, force_limit=limit)
    car.set_trajectory(trajectory_knots(JOURNEY), 0)
    times, positions, efforts = run(car)
    error = -errors(times, positions)  # how far the car is behind
    t = times * 1e-9
    t1, t2 = JOURNEY.switch_times[:2]
    # Its acceleration is at most limit / m - g, from rest: at t2 it is at most that far.
    most = 0.5 * (limit / MASS - G) * t2 ** 2
    behind_t2 = np.interp(t2, t, error)
    report(capsys, f'sim_car weak drive ({limit:.0f} N): {behind_t2 * 1e3:.0f} mm behind at '
           f't2, worst {error.max() * 1e3:.0f} mm')
    assert efforts.max() == limit
    assert behind_t2 >= JOURNEY.sample(t2).position - most > 0.5
    assert behind_t2 > np.interp(t1, t, error)


def test_new_trajectory_replaces_the_old_from_its_start():
    car = SimCar(URDF)
    first = trajectory_knots(JOURNEY)
    car.set_trajectory(first, 0)
    hold = Knots(np.array([0]), np.array([2.0]), np.array([0.0]), np.array([0.0]))
    later = Knots(np.array([0]), np.array([3.0]), np.array([0.0]), np.array([0.0]))
    car.set_trajectory(later, 5_000_000_000)
    car.set_trajectory(hold, 4_000_000_000)  # drops `later`, which starts after it
    p, _, _ = car.reference([3_999_999_999, 4_000_000_000, 6_000_000_000])
    assert p[0] == pytest.approx(float(JOURNEY.sample(3.999999999).position), abs=1e-8)
    assert list(p[1:]) == [2.0, 2.0]


def test_trajectory_ended_in_the_past_is_refused():
    car = SimCar(URDF)
    car.advance(100)
    end_ns = car.time_ns - 1
    late = Knots(np.array([0, 1_000]), np.array([0.0, 0.0]), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match='before now'):
        car.set_trajectory(late, end_ns - 1_000)
    assert car.set_trajectory(late, end_ns + 1 - 1_000) == car.time_ns  # ends now: taken


def test_reset_puts_the_car_back_at_rest_and_time_0():
    car = SimCar(URDF, initial_position=8.0)
    car.set_trajectory(trajectory_knots(plan_journey(-8.0, PAPER), 8.0), 0)
    car.advance(3000)
    assert car.position < 7.0 and car.velocity < -1.0
    car.reset()
    assert (car.time_ns, car.position, car.velocity) == (0, 8.0, 0.0)
    car.advance(3000)  # the trajectory was dropped: the car holds where it was reset
    assert car.position == pytest.approx(8.0, abs=1e-9)
    velocity_car = SimCar(URDF, command='velocity')
    velocity_car.set_velocity(1.0)
    velocity_car.advance(2000)
    velocity_car.reset()
    velocity_car.advance(2000)
    assert velocity_car.position == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('kwargs, match', [
    ({'joint_name': 'no_such_joint'}, "no joint 'no_such_joint'"),
    ({'command': 'effort'}, 'command must be one of'),
    ({'physics_rate': 0.0}, 'physics_rate must be'),
    ({'force_limit': -1.0}, 'force_limit must be'),
    ({'force_limit': float('nan')}, 'force_limit must be'),
    ({'initial_position': np.nextafter(36.0, np.inf)}, 'outside the joint'),
    ({'initial_position': np.nextafter(-4.0, -np.inf)}, 'outside the joint'),
])
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimCar(URDF, **kwargs)


def test_travel_ends_are_valid_initial_positions():
    assert SimCar(URDF, initial_position=36.0).position == 36.0
    assert SimCar(URDF, initial_position=-4.0).position == -4.0


def test_bad_urdf_and_commands_are_refused():
    with pytest.raises(ValueError, match='no <robot>'):
        SimCar('<urdf/>')
    with pytest.raises(ValueError, match='no effort limit'):
        SimCar(URDF.replace('effort="20000.0"', 'effort="0"'))
    with pytest.raises(ValueError, match='MuJoCo cannot load'):
        SimCar(URDF.replace('<child link="lift_car"/>', '<child link="nowhere"/>'))
    with pytest.raises(ValueError, match='follows trajectories'):
        SimCar(URDF).set_velocity(1.0)
    with pytest.raises(ValueError, match='follows velocity commands'):
        SimCar(URDF, command='velocity').set_trajectory(trajectory_knots(JOURNEY))
    with pytest.raises(ValueError, match='must be finite'):
        SimCar(URDF, command='velocity').set_velocity(float('nan'))
    car = SimCar(URDF)
    bad = trajectory_knots(JOURNEY)
    with pytest.raises(ValueError, match='increase strictly'):
        car.set_trajectory(bad._replace(time_ns=bad.time_ns[::-1] - bad.time_ns[-1]))
    with pytest.raises(ValueError, match='at time_from_start 0'):
        car.set_trajectory(bad._replace(time_ns=bad.time_ns + 1))
    with pytest.raises(ValueError, match='finite'):
        car.set_trajectory(bad._replace(position=bad.position * np.nan))
