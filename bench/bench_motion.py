"""Benchmark motion from a moving state against ruckig on the same cases; prints figures only.

Run: .venv/bin/python bench/bench_motion.py [cases]   (default 20000)

1. One ``plan_move`` against one ruckig ``calculate``, case by case in a Python loop,
   interleaved (ours, then ruckig's, on the same state and target), each call timed alone:
   medians and the ratio ruckig_time / our_time (> 1: ours is faster). Both sides start
   from numbers: ours builds the MotionState, ruckig's sets its input fields.
2. ``stopping_position`` over an array of states against a loop of ruckig's time-optimal
   stop (velocity control), per state.

The machine is shared: compare the columns of one run, not absolute figures across runs.
"""

import statistics
import sys
import time

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

from lift_kinematics import LiftLimits, MotionState, plan_move, stopping_position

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


def bench_plan_move(count):
    """Print medians of one plan_move and one ruckig calculate per case, and their ratio."""
    positions, velocities, accelerations = random_states(count)
    rng = np.random.default_rng(2)
    targets = positions + rng.choice([-1.0, 1.0], count) * 10.0 ** rng.uniform(-1.0, 2.0, count)
    generator, parameters, trajectory = ruckig_parts()
    ours, theirs, worst = [], [], 0.0
    clock = time.perf_counter_ns
    for p, v, a, target in zip(positions.tolist(), velocities.tolist(),
                               accelerations.tolist(), targets.tolist()):
        start = clock()
        motion = plan_move(MotionState(p, v, a), target, LIMITS)
        middle = clock()
        parameters.current_position, parameters.current_velocity = [p], [v]
        parameters.current_acceleration, parameters.target_position = [a], [target]
        if generator.calculate(parameters, trajectory) != Result.Working:
            raise RuntimeError(f'ruckig failed for {(p, v, a, target)}')
        end = clock()
        ours.append(middle - start)
        theirs.append(end - middle)
        worst = max(worst, abs(motion.duration - trajectory.duration) / trajectory.duration)
    mine, reference = statistics.median(ours) / 1e3, statistics.median(theirs) / 1e3
    print(f'plan_move vs ruckig calculate, {count} cases (v=2.5, a=1, j=2; 0.1..100 m):')
    print(f'  plan_move        median {mine:8.2f} us')
    print(f'  ruckig calculate median {reference:8.2f} us')
    print(f'  ratio ruckig_time / our_time = {reference / mine:.3f}   '
          f'(largest relative duration difference {worst:.2g})')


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
