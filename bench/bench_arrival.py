"""Benchmark arrival_times (many cars, many floors, one call); prints figures only.

Run: .venv/bin/python bench/bench_arrival.py [rounds]   (default 7)

For 20 cars x 12 floors and 1,000 cars x 12 floors (floors 3.5 m apart, cars anywhere in
the shaft, moving or at rest: uniform in v0, a0 over the states the limits can be kept
from, one in ten at rest), times in interleaved rounds, on this process's CPU time
(``time.process_time``: on a shared machine wall time also counts other processes' turns):

1. one ``arrival_times`` call for all cases (the compiled loop, ``_quick_arrival``, when
   built);
2. one call of its numpy reference, ``arrival._arrival_times_python`` (what arrival_times
   was before it was compiled: the same floats);
3. a loop of ruckig ``calculate`` per case (position control, target velocity and
   acceleration 0, set up as bench/bench_motion.py does), from numbers;
4. a loop of ``plan_move(MotionState(p, v, a), target, limits).duration`` per case;
5. one ``arrival_times`` call for the same cars with every floor 1 km higher: every case
   then cruises (closed forms, no piece to solve), the cheapest mix of cases, so its ratio
   bounds what the method can reach at this size.

Prints the medians, the ratios loop_time / arrival_times_time (> 1: one call is faster),
how many cases the reference's vectorised Newton handed to the scalar solver, and the
largest relative difference from plan_move's and from ruckig's durations. The machine is
shared: compare the columns of one run, not absolute figures across runs.
"""

import statistics
import sys
import time

from bench_motion import LIMITS, random_states, ruckig_parts
import numpy as np
from ruckig import Result

from lift_kinematics import arrival_times, MotionState, plan_move
import lift_kinematics.plan.arrival

FLOORS = np.arange(12) * 3.5  # m


def fleet(cars, seed):
    """Position, velocity, acceleration arrays of ``cars`` states in the shaft."""
    _, velocities, accelerations = random_states(cars, seed)
    rng = np.random.default_rng(seed + 1)
    resting = rng.random(cars) < 0.1
    velocities[resting], accelerations[resting] = 0.0, 0.0
    return rng.uniform(FLOORS[0], FLOORS[-1], cars), velocities, accelerations


def count_fallbacks(states, targets):
    """Return how many cases the numpy reference hands to the scalar solver."""
    scalar, calls = lift_kinematics.plan.arrival.solve_piece, []

    def counted(*arguments):
        calls.append(arguments)
        return scalar(*arguments)
    lift_kinematics.plan.arrival.solve_piece = counted
    try:
        lift_kinematics.plan.arrival._arrival_times_python(states, targets, LIMITS)
    finally:
        lift_kinematics.plan.arrival.solve_piece = scalar
    return len(calls)


def bench(cars, rounds):
    """Print the medians and ratios for ``cars`` cars at the 12 floors."""
    positions, velocities, accelerations = fleet(cars, seed=cars)
    states = MotionState(positions[:, None], velocities[:, None], accelerations[:, None])
    cars_at = zip(positions.tolist(), velocities.tolist(), accelerations.tolist())
    cases = [(p, v, a, target) for p, v, a in cars_at for target in FLOORS.tolist()]
    generator, parameters, trajectory = ruckig_parts()
    parameters.target_velocity, parameters.target_acceleration = [0.0], [0.0]
    clock = time.process_time
    times = {'arrival_times': [], 'numpy reference': [], 'ruckig loop': [],
             'plan_move loop': [], 'closed forms': []}
    reference = lift_kinematics.plan.arrival._arrival_times_python
    for _ in range(rounds):
        start = clock()
        ours = arrival_times(states, FLOORS, LIMITS).duration
        times['arrival_times'].append(clock() - start)
        start = clock()
        numpy_ours = reference(states, FLOORS, LIMITS).duration
        times['numpy reference'].append(clock() - start)
        if not np.array_equal(numpy_ours, ours):
            raise RuntimeError('arrival_times and its numpy reference differ')
        start = clock()
        arrival_times(states, FLOORS + 1000.0, LIMITS)
        times['closed forms'].append(clock() - start)
        start = clock()
        theirs = []
        for p, v, a, target in cases:
            parameters.current_position, parameters.current_velocity = [p], [v]
            parameters.current_acceleration, parameters.target_position = [a], [target]
            if generator.calculate(parameters, trajectory) != Result.Working:
                raise RuntimeError(f'ruckig failed for {(p, v, a, target)}')
            theirs.append(trajectory.duration)
        times['ruckig loop'].append(clock() - start)
        start = clock()
        planned = [plan_move(MotionState(p, v, a), target, LIMITS).duration
                   for p, v, a, target in cases]
        times['plan_move loop'].append(clock() - start)
    medians = {name: statistics.median(values) for name, values in times.items()}
    ours = ours.ravel()
    versus_plan = np.max(np.abs(ours - planned) / np.maximum(planned, 1e-300))
    versus_ruckig = np.max(np.abs(ours - theirs) / np.maximum(theirs, 1e-300))
    print(f'{cars} cars x {FLOORS.size} floors = {len(cases)} cases, {rounds} rounds '
          f'(v=2.5, a=1, j=2):')
    for name, value in medians.items():
        print(f'  {name:15s} median {value * 1e3:9.3f} ms  ({value / len(cases) * 1e9:7.0f} ns '
              'a case)')
    for name in ('ruckig loop', 'plan_move loop', 'numpy reference'):
        print(f'  ratio {name} / arrival_times = '
              f'{medians[name] / medians["arrival_times"]:.1f}')
    print(f'  ratio ruckig loop / closed forms = '
          f'{medians["ruckig loop"] / medians["closed forms"]:.1f} (the most these cars allow)')
    print(f'  the reference handed to the scalar solver: {count_fallbacks(states, FLOORS)} of '
          f'{len(cases)}; '
          f'largest relative difference from plan_move {versus_plan:.2g}, from ruckig '
          f'{versus_ruckig:.2g}')


def main():
    """Run both sizes."""
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    for cars in (20, 1000):
        bench(cars, rounds)


if __name__ == '__main__':
    main()
