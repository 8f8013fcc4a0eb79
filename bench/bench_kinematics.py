"""Benchmark the kinematics library against ruckig and numpy on the same cases; prints figures.

Run: .venv/bin/python bench/bench_kinematics.py [--quick]

The machine is shared, so every figure is a ratio of two things timed in the same run,
interleaved round by round, and the median over the rounds is printed, on two clocks: wall
time (time.perf_counter_ns) and this thread's CPU time (time.thread_time_ns, which leaves out
the time other processes hold the core: on a loaded machine the steadier of the two).
Nothing here gates on time; the two ratios issue 8 asks for are printed with their goals:

- one ``plan_journey`` call against one ruckig ``calculate`` on the same case (random
  distances 0.01-100 m at the paper's limits v=2.5, a=1, j=2), goal ruckig / ours >= 1
  (with the compiled quick path; the Python one, which a source tree without a build runs,
  is timed beside it);
- ``Journey.sample`` over 10^6 sorted times against writing its five output arrays with
  ``np.full``, goal full / sample >= 0.6 (issue 28), and over the same times shuffled, goal
  >= 0.3 (with the compiled ``_quick_plan.sample``; the Python reference is timed beside it).
"""

import statistics
import sys
import time

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from lift_kinematics import journey_time, LiftLimits, plan_journey
from lift_kinematics.plan import journey

LIMITS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0)


def ruckig_inputs(distances):
    """One ruckig InputParameter per distance (rest to rest at LIMITS), built beforehand."""
    inputs = []
    for distance in distances:
        parameters = InputParameter(1)
        parameters.current_position, parameters.target_position = [0.0], [distance]
        parameters.max_velocity = [LIMITS.max_velocity]
        parameters.max_acceleration = [LIMITS.max_acceleration]
        parameters.max_jerk = [LIMITS.max_jerk]
        inputs.append(parameters)
    return inputs


def ruckig_durations(inputs):
    """Time-optimal durations from ruckig's calculate, one call per prepared input."""
    generator, trajectory = Ruckig(1), Trajectory(1)
    durations = []
    for parameters in inputs:
        if generator.calculate(parameters, trajectory) != Result.Working:
            raise RuntimeError(f'ruckig failed for {parameters.target_position}')
        durations.append(trajectory.duration)
    return np.array(durations)


def clocks():
    """Return the wall time and this thread's CPU time, in ns."""
    return time.perf_counter_ns(), time.thread_time_ns()


def since(start):
    """Return the wall and CPU time in ns since ``start`` (a :func:`clocks` pair)."""
    wall, cpu = clocks()
    return wall - start[0], cpu - start[1]


def time_plan_loop(distances, limits=LIMITS, plan=plan_journey):
    """Time (wall, CPU; ns) planning every distance once in a Python loop."""
    start = clocks()
    for distance in distances:
        plan(distance, limits)
    return since(start)


def time_plan_loop_python_quick_path(distances):
    """Time (wall, CPU; ns) the plan loop with the Python quick path instead of the compiled."""
    compiled = journey._rest_journey
    journey._rest_journey = journey._rest_journey_python
    try:  # the Python plan_journey, which calls journey._rest_journey
        return time_plan_loop(distances, plan=journey._plan_journey_python)
    finally:
        journey._rest_journey = compiled


def time_ruckig_loop(inputs):
    """Time (wall, CPU; ns) one ruckig calculate per prepared input in a Python loop."""
    generator, trajectory = Ruckig(1), Trajectory(1)
    calculate = generator.calculate
    start = clocks()
    for parameters in inputs:
        calculate(parameters, trajectory)
    return since(start)


def time_ruckig_set_target_loop(distances):
    """Time (wall, CPU; ns) setting the target and calculating, one distance at a time."""
    generator, parameters, trajectory = Ruckig(1), InputParameter(1), Trajectory(1)
    parameters.max_velocity = [LIMITS.max_velocity]
    parameters.max_acceleration = [LIMITS.max_acceleration]
    parameters.max_jerk = [LIMITS.max_jerk]
    calculate = generator.calculate
    start = clocks()
    for distance in distances:
        parameters.target_position = [distance]
        calculate(parameters, trajectory)
    return since(start)


def timed(function, *args):
    """Time (wall, CPU; ns) one call of ``function(*args)``."""
    start = clocks()
    function(*args)
    return since(start)


def interleaved(rounds, contenders):
    """Time each named contender once per round, in turn.

    :return: {name: (median wall ns, median CPU ns)}
    """
    figures = {name: [] for name in contenders}
    for _ in range(rounds):
        for name, function in contenders.items():
            figures[name].append(function())
    return {name: tuple(statistics.median(clock) for clock in zip(*values))
            for name, values in figures.items()}


def ratios(medians, numerator, denominator):
    """Return 'wall X, CPU Y': medians[numerator] / medians[denominator] on each clock."""
    wall, cpu = (top / bottom for top, bottom in zip(medians[numerator], medians[denominator]))
    return f'wall {wall:.2f}, CPU {cpu:.2f}'


def bench_plan_against_ruckig(rounds, count):
    """Print ns per call of plan_journey and ruckig calculate and the ratio ruckig / ours."""
    rng = np.random.default_rng(1)
    distances = rng.uniform(0.01, 100.0, count).tolist()
    inputs = ruckig_inputs(distances)
    ours = np.array([plan_journey(d, LIMITS).duration for d in distances])
    np.testing.assert_allclose(ours, ruckig_durations(inputs), rtol=1e-9)
    medians = interleaved(rounds, {
        'ours': lambda: time_plan_loop(distances),
        'ours_python': lambda: time_plan_loop_python_quick_path(distances),
        'ruckig': lambda: time_ruckig_loop(inputs),
        'ruckig_set': lambda: time_ruckig_set_target_loop(distances),
    })
    per_call = {name: value[0] / count for name, value in medians.items()}
    print(f'plan_journey {per_call["ours"]:.0f} ns/call; ruckig calculate (inputs prepared) '
          f'{per_call["ruckig"]:.0f} ns/call; ruckig set target + calculate '
          f'{per_call["ruckig_set"]:.0f} ns/call (wall; {count} distances 0.01-100 m, median '
          f'of {rounds} rounds)')
    compiled = journey.plan_journey is not journey._plan_journey_python
    print(f'  ratio ruckig calculate / plan_journey: {ratios(medians, "ruckig", "ours")} '
          f'(goal >= 1; quick path {"compiled" if compiled else "in Python: NOT BUILT"}); '
          f'with set target: {ratios(medians, "ruckig_set", "ours")}')
    print(f'  with the Python quick path: {per_call["ours_python"]:.0f} ns/call, ratio '
          f'{ratios(medians, "ruckig", "ours_python")}')


def write_five_arrays(size):
    """Write five float64 arrays of ``size``: what Journey.sample must at least do."""
    return [np.full(size, 1.0) for _ in range(5)]


def bench_sample(rounds, size):
    """Print Journey.sample's rate over sorted and unsorted times against writing its outputs.

    Compiled (when built) and in Python (``journey._sample_python``), side by side.
    """
    plan = plan_journey(30.0, LIMITS)
    compiled = journey._sample is not journey._sample_python
    label = 'compiled' if compiled else 'NOT BUILT: in Python'
    times = np.linspace(0.0, plan.duration, size)
    shuffled = np.random.default_rng(2).permutation(times)
    for name, grid, goal in (('sorted', times, 0.6), ('unsorted', shuffled, 0.3)):
        medians = interleaved(rounds, {
            'sample': lambda grid=grid: timed(plan.sample, grid),
            'python': lambda grid=grid: timed(journey._sample_python, plan._pieces(), grid),
            'full': lambda: timed(write_five_arrays, size),
        })
        wall = medians['sample'][0]
        print(f'sample, {size} {name} times: {size / wall * 1e3:.1f} million samples/s '
              f'({wall / 1e6:.2f} ms, {label}; wall), in Python '
              f'{medians["python"][0] / 1e6:.2f} ms; five np.full '
              f'{medians["full"][0] / 1e6:.2f} ms')
        print(f'  ratio np.full / sample: {ratios(medians, "full", "sample")} (goal >= {goal}); '
              f'in Python {ratios(medians, "full", "python")}')


def bench_journey_time(rounds, size):
    """Print journey_time's ns per distance against a ruckig calculate per distance."""
    rng = np.random.default_rng(3)
    mixed = rng.uniform(0.05, 120.0, size)
    short = rng.uniform(0.0, LIMITS.full_acceleration_distance, size)  # all condition C
    subset = mixed[:20_000].tolist()
    inputs = ruckig_inputs(subset)
    np.testing.assert_allclose(journey_time(subset, LIMITS), ruckig_durations(inputs),
                               rtol=1e-9)
    medians = interleaved(rounds, {
        'mixed': lambda: timed(journey_time, mixed, LIMITS),
        'short': lambda: timed(journey_time, short, LIMITS),
        'ruckig': lambda: time_ruckig_loop(inputs),
    })
    ruckig_per_case = medians['ruckig'][0] / len(subset)
    for name, label in (('mixed', 'mixed distances'), ('short', 'all condition C (cbrt)')):
        per_case = medians[name][0] / size
        print(f'journey_time, {label}: {per_case:.1f} ns/distance (wall); '
              f'{ruckig_per_case / per_case:.0f}x a ruckig calculate')


def main(argv=None):
    """Run the benchmarks; ``--quick`` runs fewer rounds on smaller inputs."""
    quick = '--quick' in (sys.argv[1:] if argv is None else argv)
    # Short rounds (a few ms each), many of them: the median skips the rounds a busy machine
    # interrupted.
    bench_plan_against_ruckig(rounds=31 if quick else 151, count=2_000)
    bench_sample(rounds=5 if quick else 15, size=1_000_000)
    bench_journey_time(rounds=3 if quick else 7, size=200_000 if quick else 1_000_000)


if __name__ == '__main__':
    main()
