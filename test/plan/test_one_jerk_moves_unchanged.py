"""With four jerks unset, every result from a moving state is main 5e8e586's, to the bit.

A second digest beside test_one_jerk_unchanged.py's, for the calls issue 24 made plan four
jerks from a moving state (plan_move, plan_stop, stopping_position, arrival_times): more
states (interior, on running journeys and motions, at the edge of the limits) and targets
at the thresholds of a motion from a state: the stopping point and 1, 2 and 64 float steps
either side, the end of the motion the state is on, and random ones. Recorded by running
``_outputs`` on main 5e8e586's library (before four jerks were planned from a state); a
change of any bit of any result changes the digest.
"""

import hashlib
import math

from lift_kinematics import (arrival_times, LiftLimits, MotionState, plan_move, plan_stop,
                             stopping_position)
import numpy as np
import pytest

from support.motion_cases import edge_states, interior_states, journey_states, motion_states

# sha256 of _outputs(LiftLimits) as main 5e8e586 computes it.
MAIN = '8764367eca9e1d1b8ae543baf7da57678882c24b6bf313968fb1b50c83a11c27'
LIMIT_SETS = 30
STATES = 8  # per kind of state and limit set


def _steps(x, count):
    """``x`` moved by ``count`` float steps (negative: down)."""
    for _ in range(abs(count)):
        x = math.nextafter(x, math.copysign(math.inf, count))
    return x


def _outputs(make_limits):
    """Every float of the moving-state calls for ``make_limits(v, a, j)``, as bytes."""
    out = []
    rng = np.random.default_rng(5)
    for _ in range(LIMIT_SETS):
        v, a, j = rng.uniform(0.1, 10.0), rng.uniform(0.1, 2.5), rng.uniform(0.1, 4.0)
        limits = make_limits(float(v), float(a), float(j))
        cases = [(s, float(rng.uniform(-60.0, 60.0))) for s in interior_states(rng, limits,
                                                                               STATES)]
        cases += [(s, end) for s, end, _ in journey_states(rng, limits, STATES)]
        cases += [(s, end) for s, end, _ in motion_states(rng, limits, STATES)]
        cases += [(s, float(rng.uniform(-60.0, 60.0))) for s in edge_states(rng, limits,
                                                                            STATES)]
        for state, end in cases:
            stop = float(stopping_position(state, limits))
            targets = [end, stop] + [_steps(stop, n) for n in (-64, -2, -1, 1, 2, 64)]
            for target in targets:
                motion = plan_move(state, target, limits)
                out.append([motion.duration, motion.end_position, *motion.switch_times,
                            *motion.extent])
                out.extend(motion.sample(np.linspace(-0.1, motion.duration + 0.1, 17))[1:])
            motion = plan_stop(state, limits)
            out.append([stop, motion.duration, motion.end_position, *motion.switch_times])
            out.extend(motion.sample(np.linspace(0.0, motion.duration, 9))[1:])
        p, v0, a0 = (np.array(x) for x in zip(*(state for state, _ in cases)))
        out.append(stopping_position(MotionState(p, v0, a0), limits))
        targets = np.array([end for _, end in cases[::4]])
        arrivals = arrival_times(MotionState(p[:, None], v0[:, None], a0[:, None]),
                                 targets, limits, shaft=(-40.0, 40.0))
        out.extend([arrivals.duration, arrivals.lowest, arrivals.highest,
                    arrivals.leaves_shaft.astype(float)])
    return b''.join(np.asarray(x, dtype=np.float64).tobytes() for x in out)


@pytest.mark.parametrize('make_limits', [
    LiftLimits,
    lambda v, a, j: LiftLimits(v, a, j, jerk_start=j, jerk_end_accel=j, jerk_start_decel=j,
                               jerk_stop=j, max_deceleration=a),
], ids=['unset', 'set-equal'])
def test_moving_state_results_are_mains_to_the_bit(make_limits):
    """Unset, or set equal to max_jerk and max_acceleration (stored as unset): main's bits."""
    assert hashlib.sha256(_outputs(make_limits)).hexdigest() == MAIN
