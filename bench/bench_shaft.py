"""Benchmark the car's shaft check against plan_move on the same goals; prints figures only.

Run: .venv/bin/python bench/bench_shaft.py [cases]   (default 20000)

A goal's motion is checked against the shaft before the car takes it: ``Motion.extent``
(closed form) and the comparison with the ends (``Car._beyond_shaft``). Per case, in a
Python loop, interleaved, each call timed alone: ``plan_move`` from a state on a running
motion to a floor of the default building (the re-targets the check costs most on), then
the check of that motion. Medians of both and the ratio check / plan_move; also the check of
a motion from rest (a goal taken at rest: ``extent`` is its two ends).

The machine is shared: compare the columns of one run, not absolute figures across runs.
"""

import statistics
import sys
import time

import numpy as np

from lift_kinematics import LiftLimits, MotionState, plan_move
from lift_kinematics.car.rules import Car
from lift_kinematics.plan.floors import Floors

LIMITS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0)
BUILDING = Floors(('B1', 'G', '1', '2', '3', '4', '5', '6', '7', '8', '9', '10'),
                  (-4.0, 0.0, 4.5, 8.0, 11.5, 15.0, 18.5, 22.0, 25.5, 29.0, 32.5, 36.0))


def cases(count, seed=1):
    """Return (state, target) pairs: states of running motions, targets floor heights."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        start, end = rng.choice(BUILDING.heights, 2, replace=False).tolist()
        motion = plan_move(MotionState(start, 0.0, 0.0), end, LIMITS)
        for t in rng.uniform(0.0, motion.duration, 10).tolist():
            found.append((motion.state_at(t), float(rng.choice(BUILDING.heights))))
    return found[:count]


def bench_check(count):
    """Print medians of plan_move and of the shaft check of its motion, and their ratio."""
    car = Car(BUILDING, LIMITS, 0.0)
    clock = time.perf_counter_ns
    plans, checks, rest_checks, refused = [], [], [], 0
    for state, target in cases(count):
        start = clock()
        motion = plan_move(state, target, LIMITS)
        middle = clock()
        refused += bool(car._beyond_shaft(motion.extent))
        end = clock()
        plans.append(middle - start)
        checks.append(end - middle)
        rest = plan_move(MotionState(state.position, 0.0, 0.0), target, LIMITS)
        start = clock()
        car._beyond_shaft(rest.extent)
        rest_checks.append(clock() - start)
    plan, check = statistics.median(plans), statistics.median(checks)
    print(f'shaft check vs plan_move, {count} re-targets to floors of the default building '
          f'(v=2.5, a=1, j=2; {refused} would leave the shaft):')
    print(f'  plan_move            median {plan:9.0f} ns')
    print(f'  check (re-target)    median {check:9.0f} ns   ratio check / plan_move = '
          f'{check / plan:.3f}')
    print(f'  check (from rest)    median {statistics.median(rest_checks):9.0f} ns')


if __name__ == '__main__':
    bench_check(int(sys.argv[1]) if len(sys.argv) > 1 else 20000)
