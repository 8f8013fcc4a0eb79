"""Where four-jerk plans from a state change form: the turn and the targets' thresholds.

Read from the planner's own pieces (lift_kinematics.plan.four_jerk_moves), for the tests
that put states and targets at these thresholds and a float step either side.
"""

import math

from lift_kinematics import plan_stop
from lift_kinematics.plan import four_jerk_moves


def turn_acceleration(state, limits):
    """Return |A| where a reversing brake (V reaches 0 before A under +j4) turns, or None."""
    sign = four_jerk_moves.travel_sign(state.velocity, state.acceleration)
    v0, a0, j4 = sign * state.velocity, sign * state.acceleration, limits.jerks[3]
    if a0 < 0.0 and v0 - 0.5 * a0 * a0 / j4 < -1e-12 * v0:
        return math.sqrt(a0 * a0 - 2.0 * j4 * v0)
    return None


def target_thresholds(state, limits):
    """Targets where the plan from ``state`` changes form, from the planner's own pieces.

    The stopping point, where easing the braking turns to speeding up, where the reach and
    the slow-down get a constant phase, and full speed (m, absolute).
    """
    sign = four_jerk_moves.travel_sign(state.velocity, state.acceleration)
    v0, a0 = sign * state.velocity, sign * state.acceleration
    frame = four_jerk_moves.frame(v0, a0, limits)
    if turn_acceleration(state, limits) is not None:  # it turns first: its own thresholds
        return [plan_stop(state, limits).end_position]
    members = [four_jerk_moves.stop_member(v0, a0, frame)]
    low = (v0 + 0.5 * a0 * a0 / frame.j2 if a0 >= 0.0
           else max(v0 - 0.5 * a0 * a0 / frame.j4, 0.0))
    if a0 < 0.0:
        members.append(four_jerk_moves._member_a1(v0, a0, 0.0, frame))
    speeds = [frame.v, frame.down.flat_speed]
    a1_flat = frame.a * frame.a * frame.up.k + (low if a0 < 0.0 else v0 - 0.5 * a0 * a0
                                                / frame.j1)
    speeds.append(a1_flat)
    members += [four_jerk_moves._member_vp(v0, a0, vp, frame) for vp in speeds
                if low < vp <= frame.v]
    return [state.position + sign * four_jerk_moves.displacement(v0, m) for m in members]
