"""Benchmark four-jerk plans against one-jerk plans and ruckig; verify them at scale. Prints.

Run: .venv/bin/python bench/bench_four_jerks.py [--quick] [--plans]

As bench_kinematics.py: every figure a ratio of things timed in the same run, interleaved
round by round, median over the rounds, wall and this thread's CPU time. Nothing gates on
time; the ratio issue 24 asks for is printed with its goal:

- one ``plan_journey`` with four different jerks and a deceleration limit of its own (the
  note's Gefran ADL300 tuning: j1 0.5, j2 j3 1.4, j4 0.8 m/s^3, a 0.6, b 0.5 m/s^2, v 1.6
  m/s) against one ruckig ``calculate`` with one jerk (1.4) and the same v, a and b (its
  min_acceleration) as a cost reference, goal ruckig / ours >= 2; the one-jerk plan_journey
  beside them; on distances 0.01-100 m (mostly at full speed), at full speed only, and on
  0.01 m to the full-speed distance (none at full speed: the closed forms and the mixed
  case's solver; the one-jerk plan's cases B and C take its full path, in Python); and case
  by case of the template (full speed; no cruise with both constant phases, with one, the
  speed-up's or the slow-down's (FOUR and its mirror MIRROR), and with none) against ruckig
  with the same limits (--plans: these plan timings only);
- ``journey_time`` over 10^6 distances with four jerks and with one;
- ``plan_move`` from moving states (on running four-jerk motions) to random targets with
  four jerks, with one jerk (the same states), and ruckig ``calculate`` to rest at the
  target from the same state (one jerk, v, a, b), side by side;
- the verification of test/plan/test_four_jerks.py at a larger scale: the library against
  the independent reference (test/support/four_jerk_reference.py) over 10,000 limit sets
  (2,000 with --quick), every journey sampled, and the largest errors.
"""

from pathlib import Path
import sys
import time

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from lift_kinematics import (journey_time, LiftLimits, MotionState, plan_journey, plan_move,
                             plan_stop)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from bench_kinematics import interleaved, ratios, timed  # noqa: E402 - this folder's helpers
from support.four_jerk_reference import compare, library_cases  # noqa: E402

FOUR = LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4, jerk_start_decel=1.4,
                  jerk_stop=0.8, max_deceleration=0.5)
ONE = LiftLimits(1.6, 0.6, 1.4)
# FOUR's mirror in time (j1 <-> j4, j2 <-> j3, a <-> b): its mixed case has the constant
# phase in the speed-up (FOUR's: in the slow-down).
MIRROR = LiftLimits(1.6, 0.5, 1.4, jerk_start=0.8, jerk_end_accel=1.4, jerk_start_decel=1.4,
                    jerk_stop=0.5, max_deceleration=0.6)


def ruckig_inputs(distances, limits):
    """One ruckig InputParameter per distance: one jerk (max_jerk), v, a and -b."""
    inputs = []
    for distance in distances:
        parameters = InputParameter(1)
        parameters.current_position, parameters.target_position = [0.0], [distance]
        parameters.max_velocity = [limits.max_velocity]
        parameters.max_acceleration = [limits.max_acceleration]
        parameters.min_acceleration = [-limits.deceleration]
        parameters.max_jerk = [limits.max_jerk]
        inputs.append(parameters)
    return inputs


def time_ruckig(inputs):
    """Time (wall, CPU; ns) one ruckig calculate per prepared input."""
    generator, trajectory = Ruckig(1), Trajectory(1)
    calculate = generator.calculate
    start = time.perf_counter_ns(), time.thread_time_ns()
    for parameters in inputs:
        if calculate(parameters, trajectory) != Result.Working:
            raise RuntimeError(f'ruckig failed for {parameters.target_position}')
    return time.perf_counter_ns() - start[0], time.thread_time_ns() - start[1]


def time_plans(distances, limits):
    """Time (wall, CPU; ns) one plan_journey per distance."""
    start = time.perf_counter_ns(), time.thread_time_ns()
    for distance in distances:
        plan_journey(distance, limits)
    return time.perf_counter_ns() - start[0], time.thread_time_ns() - start[1]


def bench_plans(rounds, count, low, high, label):
    """Print ns per plan: four jerks, one jerk, ruckig; and the ratios."""
    distances = np.random.default_rng(1).uniform(low, high, count).tolist()
    inputs = ruckig_inputs(distances, FOUR)
    medians = interleaved(rounds, {
        'four': lambda: time_plans(distances, FOUR),
        'one': lambda: time_plans(distances, ONE),
        'ruckig': lambda: time_ruckig(inputs),
    })
    per = {name: value[0] / count for name, value in medians.items()}
    cases = sorted({plan_journey(d, FOUR).case for d in distances})
    print(f'{label}: plan_journey four jerks {per["four"]:.0f} ns, one jerk {per["one"]:.0f} '
          f'ns, ruckig calculate {per["ruckig"]:.0f} ns (wall per call; cases {cases})')
    print(f'  ratio ruckig / four-jerk plan: {ratios(medians, "ruckig", "four")} (goal >= 2); '
          f'four / one jerk: {ratios(medians, "four", "one")}')


def case_ranges(limits):
    """(label, lowest, highest distance in m) of each case of ``limits``' template."""
    template = limits._template
    flat = 'speed-up' if template.flat_first is template.up else 'slow-down'
    return [('full speed (cruise; both constant phases)', template.full_speed_distance,
             100.0),
            ('both flat (no cruise; both constant phases)', template.both_flat_from,
             template.full_speed_distance),
            (f'mixed (no cruise; constant phase in the {flat} only)',
             template.both_ramps_below, template.both_flat_from),
            ('both ramps (no cruise; no constant phase)', 0.001, template.both_ramps_below)]


def bench_cases(rounds, count):
    """Print, case by case of the template, ns per four-jerk plan and per ruckig calculate."""
    print('plan_journey with four jerks against ruckig calculate, case by case (wall ns per '
          f'call, median of {rounds} rounds; goal ruckig / ours >= 2):')
    for name, limits in (('FOUR', FOUR), ('MIRROR', MIRROR)):
        for label, low, high in case_ranges(limits):
            distances = np.random.default_rng(2).uniform(low, high, count)
            distances = np.minimum(np.maximum(distances, low),
                                   np.nextafter(high, 0.0)).tolist()
            assert {plan_journey(d, limits).case for d in distances} == {
                label.split(' (')[0]}, label
            inputs = ruckig_inputs(distances, limits)
            medians = interleaved(rounds, {
                'four': lambda: time_plans(distances, limits),
                'ruckig': lambda: time_ruckig(inputs),
            })
            per = {key: value[0] / count for key, value in medians.items()}
            print(f'  {name} {label}, {low:.3g}-{high:.3g} m: four jerks {per["four"]:.0f} '
                  f'ns, ruckig {per["ruckig"]:.0f} ns; ruckig / ours '
                  f'{ratios(medians, "ruckig", "four")}')


def bench_journey_time(rounds, size):
    """Print journey_time's ns per distance with four jerks and with one."""
    distances = np.random.default_rng(3).uniform(0.01, 60.0, size)
    medians = interleaved(rounds, {
        'four': lambda: timed(journey_time, distances, FOUR),
        'one': lambda: timed(journey_time, distances, ONE),
    })
    print(f'journey_time over {size} distances 0.01-60 m: four jerks '
          f'{medians["four"][0] / size:.1f} ns/distance, one jerk '
          f'{medians["one"][0] / size:.1f} ns/distance; ratio four / one '
          f'{ratios(medians, "four", "one")}')


def moving_cases(count):
    """States on running four-jerk motions (valid for FOUR and ONE) and random targets."""
    rng = np.random.default_rng(5)
    states = []
    while len(states) < count:
        start = MotionState(float(rng.uniform(-20.0, 20.0)), 0.0, 0.0)
        motion = plan_move(start, float(rng.uniform(-30.0, 30.0)), FOUR)
        states += [motion.state_at(t) for t in rng.uniform(0.0, motion.duration, 50)]
    return states[:count], rng.uniform(-30.0, 30.0, count).tolist()


def time_moves(states, targets, limits):
    """Time (wall, CPU; ns) one plan_move per state and target."""
    start = time.perf_counter_ns(), time.thread_time_ns()
    for state, target in zip(states, targets):
        plan_move(state, target, limits)
    return time.perf_counter_ns() - start[0], time.thread_time_ns() - start[1]


def ruckig_moves(states, targets, limits):
    """One ruckig InputParameter per state and target: to rest, one jerk, v, a and -b."""
    inputs = ruckig_inputs(targets, limits)
    for parameters, state in zip(inputs, states):
        parameters.current_position = [state.position]
        parameters.current_velocity = [state.velocity]
        parameters.current_acceleration = [state.acceleration]
    return inputs


def bench_moves(rounds, count):
    """Print ns per plan_move from a moving state: four jerks, one jerk, ruckig; ratios."""
    states, targets = moving_cases(count)
    inputs = ruckig_moves(states, targets, FOUR)
    medians = interleaved(rounds, {
        'four': lambda: time_moves(states, targets, FOUR),
        'one': lambda: time_moves(states, targets, ONE),
        'ruckig': lambda: time_ruckig(inputs),
    })
    per = {name: value[0] / count for name, value in medians.items()}
    behind = sum(plan_stop(s, FOUR).end_position - s.position > 0.0 > t - s.position or
                 plan_stop(s, FOUR).end_position - s.position < 0.0 < t - s.position
                 for s, t in zip(states, targets))
    print(f'plan_move from {count} states on running motions to random targets '
          f'({behind} reversals): four jerks {per["four"]:.0f} ns, one jerk {per["one"]:.0f} '
          f'ns, ruckig calculate {per["ruckig"]:.0f} ns (wall per call)')
    print(f'  ratio ruckig / four-jerk plan_move: {ratios(medians, "ruckig", "four")}; '
          f'four / one jerk: {ratios(medians, "four", "one")}')


def verify(limit_sets):
    """Print the largest errors of the library against the reference over many cases."""
    start = time.perf_counter()
    cases = library_cases(seed=99, limit_sets=limit_sets, random_distances=42,
                          samples_per_journey=8)
    errors = compare(cases)
    print(f'verification: {errors.cases} cases ({np.count_nonzero(cases.at_threshold)} at a '
          f'threshold or a float step beside one), {cases.sample_times.size} samples, '
          f'{time.perf_counter() - start:.0f} s')
    print(f'  duration {errors.duration:.2e}, journey_time {errors.journey_time:.2e}, phases '
          f'{errors.phases:.2e} (relative, goal 1e-12); samples A {errors.acceleration:.2e}, '
          f'V {errors.velocity:.2e}, D {errors.position:.2e} (SI, goal 1e-10); jerk '
          f'mismatches {errors.jerk_mismatches}')
    print(f'  peaks beyond a limit {errors.peak_excess:.2e} (four jerks; one jerk '
          f'{errors.one_jerk_peak_excess:.2e}), samples {errors.sample_excess:.2e}; end state '
          f'{errors.end_state!r} (0: exactly (d, 0, 0))')


def main():
    """Run the benchmarks (smaller with --quick)."""
    quick = '--quick' in sys.argv[1:]
    rounds = 5 if quick else 15
    full = FOUR.full_speed_distance
    bench_plans(rounds, 20_000, 0.01, 100.0, 'distances 0.01-100 m')
    bench_plans(rounds, 20_000, full, 100.0, f'distances {full:.2f}-100 m (full speed)')
    bench_plans(rounds, 20_000, 0.01, full, f'distances 0.01-{full:.2f} m (no cruise)')
    bench_cases(rounds, 20_000)
    if '--plans' in sys.argv[1:]:
        return
    bench_journey_time(rounds, 1_000_000)
    bench_moves(rounds, 2_000)
    verify(2_000 if quick else 10_000)


if __name__ == '__main__':
    main()
