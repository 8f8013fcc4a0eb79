"""Four-jerk motion from a state (plan_move, plan_stop, stopping_position, arrival_times).

From rest, plan_move is plan_journey's four-jerk journey: the same phases and switch times,
exactly, each phase with its own jerk (docs/four_jerks.md, "From a moving state").
"""

import numpy as np
import pytest

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.plan.move import MotionState, plan_move

GEFRAN = LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4, jerk_start_decel=1.4,
                    jerk_stop=0.8, max_deceleration=0.5)
# Unequal halves with the mixed case (one half flat, one a ramp) between its thresholds.
MIXED = LiftLimits(2.5, 1.0, 2.0, jerk_start=0.7, jerk_end_accel=3.0, jerk_start_decel=1.2,
                   jerk_stop=4.0, max_deceleration=0.4)


@pytest.mark.parametrize('limits', [GEFRAN, MIXED])
def test_plan_move_from_rest_is_the_four_jerk_journey(limits):
    """Same journey, duration, switch times; the jerks J of each phase are +-j1..j4."""
    template = limits._template
    distances = [0.0, 1e-3, template.both_ramps_below, template.both_flat_from,
                 template.full_speed_distance, 0.5 * (template.both_ramps_below
                                                      + template.both_flat_from), 2.7, 30.0]
    j1, j2, j3, j4 = limits.jerks
    for d in distances:
        for signed in (d, -d):
            start = 4.0
            motion = plan_move(MotionState(start, 0.0, 0.0), start + signed, limits)
            journey = plan_journey((start + signed) - start, limits)
            assert motion.journey == journey
            assert motion.condition == journey.condition
            assert motion.duration == journey.duration
            np.testing.assert_array_equal(motion.switch_times, journey.switch_times)
            if journey.duration == 0.0:
                continue
            # Mid-phase jerks: the phases of non-zero length of +j1, 0, -j2, 0, -j3, 0, +j4.
            edges = np.concatenate(([0.0], journey.switch_times))
            middles = 0.5 * (edges[:-1] + edges[1:])
            sign = np.sign(signed)
            expected = [sign * jerk for jerk, length in zip(
                (j1, 0.0, -j2, 0.0, -j3, 0.0, j4), journey.phase_times) if length > 0.0]
            np.testing.assert_array_equal(motion.sample(middles).jerk, expected)
            np.testing.assert_array_equal(motion.sample(middles).jerk,
                                          journey.sample(middles).jerk)
            # The samples are the journey's, placed at the start (to rounding: 1e-12 SI).
            t = np.linspace(0.0, journey.duration, 501)
            ours, theirs = motion.sample(t), journey.sample(t)
            for name in ('acceleration', 'velocity'):
                np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name),
                                           rtol=0, atol=1e-12)
            np.testing.assert_allclose(ours.position - start, theirs.position, rtol=0,
                                       atol=1e-12)
            end = motion.sample(journey.duration)
            assert (end.position, end.velocity, end.acceleration) == (start + signed, 0.0, 0.0)
            assert motion.extent == (min(start, start + signed), max(start, start + signed))
