"""Benchmark motion from a moving state against ruckig on the same cases; prints figures only.

Run: .venv/bin/python bench/bench_motion.py [cases]   (default 20000)

1. The moving-state mix, ``cases`` cases of each kind: random states and targets (mixed),
   targets ahead of the stopping point, behind it (a reversal), states at the speed limit
   (over it by rounding, 1e-13 relative, as a running motion leaves them), and at rest. Per
   case, interleaved and each call timed alone: one ``plan_move`` (one jerk), one ruckig
   ``calculate`` to rest at the target, one ``plan_move`` with four jerks (the same state
   and target; ruckig has one jerk, so its calculate is the yardstick), one ``plan_stop``,
   one ruckig velocity-control calculate to rest and one ``plan_stop`` with four jerks
   (against the same velocity-control calculate). Medians, and ratios ruckig_time /
   our_time side by side (> 1: ours is faster). Both sides start from numbers: ours builds
   the MotionState, ruckig's sets its input fields.
2. ``stopping_position`` over an array of states against a loop of ruckig's time-optimal
   stop (velocity control), per state.

The machine is shared: compare the columns of one run, not absolute figures across runs.
"""

import statistics
import sys
import time

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

from lift_kinematics import LiftLimits, MotionState, plan_move, plan_stop, stopping_position

LIMITS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0)


def random_states(count, seed=1):
    """Position, velocity, acceleration arrays of valid states (uniform in v0, a0)."""
    rng = np.random.default_rng(seed)
    v, a, j = LIMITS.max_velocity, LIMITS.max_acceleration, LIMITS.max_jerk
    v0, a0 = rng.uniform(-v, v, 3 * count), rng.uniform(-a, a, 3 * count)
    keep = np.flatnonzero(np.abs(v0 + a0 * np.abs(a0) / (2.0 * j)) < v)[:count]
    return rng.uniform(-50.0, 50.0, count), v0[keep], a0[keep]


def ruckig_parts(interface=ControlInterface.Position):
    """Return a ruckig generator, input (limits set) and trajectory, one degree of freedom."""
    generator, parameters, trajectory = Ruckig(1), InputParameter(1), Trajectory(1)
    parameters.control_interface = interface
    parameters.max_velocity = [LIMITS.max_velocity]
    parameters.max_acceleration = [LIMITS.max_acceleration]
    parameters.max_jerk = [LIMITS.max_jerk]
    return generator, parameters, trajectory


# Four jerks, each at least max_jerk: every state of the mix can be planned with them too.
FOUR_JERKS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0, jerk_start=2.5,
                        jerk_end_accel=2.2, jerk_start_decel=3.0, jerk_stop=2.4)


def mix(count):
    """Return {kind: (positions, velocities, accelerations, targets)}, ``count`` cases each."""
    positions, velocities, accelerations = random_states(count)
    rng = np.random.default_rng(2)
    steps = 10.0 ** rng.uniform(-1.0, 2.0, count)
    stops = stopping_position(MotionState(positions, velocities, accelerations), LIMITS)
    # the direction of travel at the stopping point: the sign of v0, else of a0
    travel = np.where(velocities != 0.0, np.sign(velocities), np.sign(accelerations))
    edge = rng.choice([-1.0, 1.0], count) * LIMITS.max_velocity * (1.0 + 1e-13)
    rest = np.zeros(count)
    return {
        'mixed': (positions, velocities, accelerations,
                  positions + rng.choice([-1.0, 1.0], count) * steps),
        'ahead': (positions, velocities, accelerations, stops + travel * steps),
        'behind (reversal)': (positions, velocities, accelerations, stops - travel * steps),
        'at the speed limit': (positions, edge, rest, positions + np.sign(edge) * (
            5.0 + steps)),
        'at rest': (positions, rest, rest, positions + rng.choice([-1.0, 1.0], count) * steps),
    }


def time_kind(positions, velocities, accelerations, targets):
    """Return the median times (us) of the six calls per case, and the worst duration gap."""
    generator, parameters, trajectory = ruckig_parts()
    stopper, stop_parameters, stop_trajectory = ruckig_parts(ControlInterface.Velocity)
    stop_parameters.target_velocity, stop_parameters.target_acceleration = [0.0], [0.0]
    # plan_move, ruckig, four-jerk plan_move, plan_stop, ruckig stop, four-jerk plan_stop
    times = [[], [], [], [], [], []]
    worst = 0.0
    clock = time.perf_counter_ns
    for p, v, a, target in zip(positions.tolist(), velocities.tolist(),
                               accelerations.tolist(), targets.tolist()):
        t0 = clock()
        motion = plan_move(MotionState(p, v, a), target, LIMITS)
        t1 = clock()
        parameters.current_position, parameters.current_velocity = [p], [v]
        parameters.current_acceleration, parameters.target_position = [a], [target]
        if generator.calculate(parameters, trajectory) != Result.Working:
            raise RuntimeError(f'ruckig failed for {(p, v, a, target)}')
        t2 = clock()
        plan_move(MotionState(p, v, a), target, FOUR_JERKS)
        t3 = clock()
        plan_stop(MotionState(p, v, a), LIMITS)
        t4 = clock()
        stop_parameters.current_position, stop_parameters.current_velocity = [p], [v]
        stop_parameters.current_acceleration = [a]
        stopper.calculate(stop_parameters, stop_trajectory)
        t5 = clock()
        plan_stop(MotionState(p, v, a), FOUR_JERKS)
        t6 = clock()
        for column, (start, end) in zip(times, ((t0, t1), (t1, t2), (t2, t3), (t3, t4),
                                                (t4, t5), (t5, t6))):
            column.append(end - start)
        worst = max(worst, abs(motion.duration - trajectory.duration) / trajectory.duration)
    return [statistics.median(column) / 1e3 for column in times], worst


def bench_plan_move(count):
    """Print the medians of plan_move, plan_stop and ruckig per kind, and their ratios."""
    print(f'moving-state mix, {count} cases a kind (v=2.5, a=1, j=2; four jerks '
          'j1..j4 = 2.5, 2.2, 3.0, 2.4; 0.1..100 m): median us of one call,\n'
          '  ratio = ruckig_time / our_time (> 1: ours is faster)')
    print(f'  {"kind":20s} {"plan_move":>9s} {"ruckig":>7s} {"ratio":>6s} | {"4 jerks":>8s} '
          f'{"ratio":>6s} | {"plan_stop":>9s} {"ruckig":>7s} {"ratio":>6s} | {"4 jerks":>8s} '
          f'{"ratio":>6s} | worst gap')
    for kind, case in mix(count).items():
        (move, ruckig, four, stop, ruckig_stop, four_stop), worst = time_kind(*case)
        print(f'  {kind:20s} {move:9.2f} {ruckig:7.2f} {ruckig / move:6.2f} | {four:8.2f} '
              f'{ruckig / four:6.2f} | {stop:9.2f} {ruckig_stop:7.2f} '
              f'{ruckig_stop / stop:6.2f} | {four_stop:8.2f} {ruckig_stop / four_stop:6.2f} | '
              f'{worst:.2g}')
    print('  (worst gap: largest relative difference of the one-jerk plan_move duration from '
          "ruckig's)")


def bench_stopping_position(count):
    """Print stopping_position over an array of states against ruckig's stop per state."""
    positions, velocities, accelerations = random_states(count, seed=3)
    states = MotionState(positions, velocities, accelerations)
    start = time.perf_counter()
    ends = stopping_position(states, LIMITS)
    ours = time.perf_counter() - start
    generator, parameters, trajectory = ruckig_parts(ControlInterface.Velocity)
    parameters.target_velocity, parameters.target_acceleration = [0.0], [0.0]
    theirs = np.empty(count)
    start = time.perf_counter()
    for i, (p, v, a) in enumerate(zip(positions.tolist(), velocities.tolist(),
                                      accelerations.tolist())):
        parameters.current_position, parameters.current_velocity = [p], [v]
        parameters.current_acceleration = [a]
        generator.calculate(parameters, trajectory)
        theirs[i] = trajectory.at_time(trajectory.duration)[0][0]
    reference = time.perf_counter() - start
    print(f'stopping_position over {count} states: {ours / count * 1e9:.0f} ns a state; '
          f'ruckig stop loop {reference / count * 1e9:.0f} ns a state; ratio '
          f'{reference / ours:.1f} (largest difference {np.max(np.abs(ends - theirs)):.2g} m)')


def main():
    """Run both benchmarks."""
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
    bench_plan_move(count)
    bench_stopping_position(5 * count)


if __name__ == '__main__':
    main()
