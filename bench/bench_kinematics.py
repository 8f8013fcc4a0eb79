"""Benchmark the kinematics library against ruckig on the same cases; prints figures only.

Run: .venv/bin/python bench/bench_kinematics.py   (timings are ratios within one run; the
machine is shared, so compare the columns, not absolute figures across runs)
"""

import time

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from lift_kinematics import journey_time, LiftLimits, plan_journey

LIMITS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0)


def best_of(repeats, function):
    """Return the shortest wall time in s of ``repeats`` calls of ``function``."""
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def ruckig_loop(distances):
    """Time-optimal durations from ruckig's calculate, one call per distance."""
    generator, parameters, trajectory = Ruckig(1), InputParameter(1), Trajectory(1)
    parameters.max_velocity = [LIMITS.max_velocity]
    parameters.max_acceleration = [LIMITS.max_acceleration]
    parameters.max_jerk = [LIMITS.max_jerk]
    durations = np.empty(len(distances))
    for i, distance in enumerate(distances):
        parameters.target_position = [distance]
        if generator.calculate(parameters, trajectory) != Result.Working:
            raise RuntimeError(f'ruckig failed for {distance}')
        durations[i] = trajectory.duration
    return durations


def main():
    """Print samples/s, journey_time speed-up over ruckig and per-plan times."""
    rng = np.random.default_rng(1)
    distances = rng.uniform(0.05, 120.0, 1_000_000)
    journey = plan_journey(30.0, LIMITS)
    times = np.linspace(0.0, journey.duration, 1_000_000)

    t_sample = best_of(5, lambda: journey.sample(times))
    print(f'sample: {times.size / t_sample / 1e6:.1f} million samples/s '
          f'({t_sample * 1e3:.1f} ms for {times.size} points)')

    t_ours = best_of(5, lambda: journey_time(distances, LIMITS))
    subset = distances[:50_000]
    t_ruckig = best_of(3, lambda: ruckig_loop(subset))
    ours_per_case, ruckig_per_case = t_ours / distances.size, t_ruckig / subset.size
    np.testing.assert_allclose(journey_time(subset, LIMITS), ruckig_loop(subset), rtol=1e-9)
    print(f'journey_time: {ours_per_case * 1e9:.1f} ns/case over {distances.size} distances; '
          f'ruckig calculate loop {ruckig_per_case * 1e9:.0f} ns/case; '
          f'speed-up {ruckig_per_case / ours_per_case:.0f}x')

    short = rng.uniform(0.0, LIMITS.full_acceleration_distance, 1_000_000)  # all condition C
    t_short = best_of(5, lambda: journey_time(short, LIMITS))
    t_ruckig_short = best_of(3, lambda: ruckig_loop(short[:50_000]))
    print(f'journey_time, all condition C (cbrt): {t_short / short.size * 1e9:.1f} ns/case; '
          f'ruckig {t_ruckig_short / 50_000 * 1e9:.0f} ns/case; '
          f'speed-up {t_ruckig_short / 50_000 / (t_short / short.size):.0f}x')

    few = distances[:20_000].tolist()
    t_plan = best_of(5, lambda: [plan_journey(d, LIMITS) for d in few])
    t_calc = best_of(5, lambda: ruckig_loop(few))
    print(f'plan_journey: {t_plan / len(few) * 1e6:.2f} us/call; ruckig set target + calculate '
          f'{t_calc / len(few) * 1e6:.2f} us/call; ratio {t_calc / t_plan:.2f}x')


if __name__ == '__main__':
    main()
