"""Arrival times of many cars at many floors in one call: :func:`plan_move` vectorised.

A dispatcher or a traffic study asks, for every car (a :class:`MotionState`, moving or at
rest) and every floor (a target height, m), how long the car would take to come to rest
there: ``plan_move(state, target, limits).duration``, for arrays of states and targets.
:func:`arrival_times` computes it as :mod:`lift_kinematics.plan.move` does, element by element
and with the same float operations (see that module's docstring for the family of profiles,
and :mod:`lift_kinematics.plan.profile` for its pieces, whose vectorised forms are used here):

- from rest, Peters' journey time (:func:`lift_kinematics.plan.journey.journey_durations`);
- a target within rounding of the stopping point: the shortest stop;
- else, in the up frame (a target behind the stopping point is mirrored), the family
  member reaching the target: its points (where a limit starts or stops binding) depend on
  the state only and are tabulated once per state and frame; a target beyond the last is
  reached with a cruise at v (closed form); a target at a point is that point's member;
  else the piece between two points is solved by Newton steps with the exact derivative,
  vectorised over the cases (the pieces where a1 = a2 = a, a quadratic in vp that Newton
  starts from its root and ends in one or two steps, apart from the others), each case
  stopping at the scalar routine's convergence test and leaving the arrays then. A case
  not converged after :data:`_NEWTON_STEPS` steps, or among the last few still iterating
  (fewer than :data:`_VECTOR_MINIMUM`), is handed to the scalar routine
  (:func:`lift_kinematics.plan.move.solve_piece`, plan_move's own solver, from the same
  bracket), which solves it as plan_move does.
- the durations and turning points are computed once per member used: the last point of
  each row (the member of every case that cruises), the shortest stop of each state, and
  the members of the other cases.

The floats are plan_move's, operation for operation, so the durations are plan_move's to
the bit but for journeys from rest (numpy's cube root against the math module's: a few
float steps).
Matching operation for operation matters where the displacement is flat in the variable
solved for (a target just beyond the stopping point): there the root is ill-conditioned
and plan_move's own steps decide which float it ends on, so those steps are repeated.

This is :func:`_arrival_times_python`, the reference. With one-jerk limits
:func:`arrival_times` runs the same floats compiled (``_quick_arrival.c``, which setup.py
builds), case by case in C order: per state its stop and, on first use per frame, its
points, each point's member, displacement and summary, shared by the cases of that state
that follow each other (a car's floors, for states of shape (cars, 1)); per case the
bisection and plan_move's own Newton steps (``solve_piece``'s, at most 100). It declines
anything the reference refuses, and the reference then raises its error; the cube root of
a short journey from rest (condition C) is left to numpy's, as here. Without the build,
and with four-jerk limits, the reference runs.

The lowest and highest positions of each motion are closed forms: in the up frame the
velocity falls while A < 0 in the first phase, then rises to its peak and falls to rest
without changing sign, so the position has at most a local maximum (where V first crosses 0
downwards, in the first phase) and a local minimum (where V crosses 0 upwards, before the
peak) besides the start and the end.
All quantities are SI (REP 103) and float64.
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan.floors import SHAFT_SLACK_M
from lift_kinematics.plan.journey import _require_finite, journey_durations, LiftLimits
from lift_kinematics.plan.move import checked_state, MotionState, plan_move, solve_piece
from lift_kinematics.plan.profile import (
    at_a1_array, at_peak_array, displacement, EDGE_RTOL, family_constants_array, member_array,
    member_vp_array, piece_array, planning_limits_array, stop_profile_array, TARGET_RTOL, VP)

# Newton steps taken for all cases together; the scalar solver finishes those not converged
# by then (measured: none of bench/bench_arrival.py's cases, which take at most 11; some of
# test_arrival's, where a quarter of the targets lie just beyond the stopping point and the
# steps approach the root slowly from the far side). It also takes a group of pieces, or the
# last still iterating, once fewer than _VECTOR_MINIMUM are left: a vectorised step of the
# a1, a2 and u pieces is some 190 numpy calls and costs about as much whether it holds 1 or
# 200 cases, as much as solve_piece solving some ten cases to the end (measured; 16 was
# about as fast as 8 and 32 in bench_arrival, 64 slower).
_NEWTON_STEPS = 16
_VECTOR_MINIMUM = 16

# At most five points along the family while a1 < a, three while a1 = a (see move._plan_up).
_POINTS = 8


class Arrivals(NamedTuple):
    """Arrival times and the extent of each motion; float64 (bool) arrays of one shape."""

    duration: np.ndarray  # s from the state's instant to rest at the target
    lowest: np.ndarray  # m, the lowest position over the motion
    highest: np.ndarray  # m, the highest position over the motion
    leaves_shaft: np.ndarray  # bool: lowest or highest beyond the shaft by > SHAFT_SLACK_M


def _points(v0, a0, v, a, j, vn, k):
    """Tabulate the points of move._plan_up for each row (a state in one frame).

    :return: ``(count, table)``: the number of points per row, and a (7, 8 * rows) array
        of the points (point i of row r in column 8*r + i; columns past the count are
        unused), its rows: x, the kind (1 ``'vp'``, 0 ``'a1'``), the family member (a1, h1,
        a2, h2) and its displacement (m)
    """
    rows = v0.size
    a1_cruise = np.sqrt(np.maximum(k + j * v, 0.0))
    has_low = (vn >= 0.0) | (k <= a * a)
    a1_low = np.where(vn >= 0.0, a0, np.sqrt(np.maximum(k, 0.0)))
    reaches_a = ~has_low | (a1_cruise > a)
    vp_low = np.where(has_low, np.maximum((a * a - k) / j, 0.0), 0.0)
    a1_high = np.minimum(a, a1_cruise)
    edge = np.sqrt(np.maximum(a * a + k, 0.0))
    # The candidates in order: the ends of the a1 points and the peak points (in order but
    # for rounding), those between them where they lie strictly inside (-edge < 0 < edge).
    slope = a * a / j  # vp where a2 reaches a
    candidates = np.stack((np.minimum(a1_low, a1_high), -edge, np.zeros(rows), edge,
                           np.maximum(a1_low, a1_high), np.minimum(vp_low, v), slope,
                           np.maximum(vp_low, v)), axis=1)
    inside = (a1_low[:, None] < candidates[:, 1:4]) & (candidates[:, 1:4] < a1_high[:, None])
    inside[:, ::2] &= (a * a + k > 0.0)[:, None]
    used = np.stack((has_low, *(inside & has_low[:, None]).T, has_low, reaches_a,
                     reaches_a & (vp_low < slope) & (slope < v), reaches_a), axis=1)
    count = np.count_nonzero(used, axis=1)
    rank = np.cumsum(used, axis=1) - 1  # the position of each point in its row
    table = np.empty((7, rows * _POINTS))
    per_row = np.stack((a, k, v0, a0))
    for first, end, member, kind in ((0, 5, at_a1_array, 0.0), (5, _POINTS, at_peak_array, 1.0)):
        row, column = np.nonzero(used[:, first:end])
        column += first
        columns = row * _POINTS + rank[row, column]
        x = candidates[row, column]
        a_p, k_p, v0_p, a0_p = per_row.take(row, axis=1)
        profile = np.broadcast_arrays(*member(x, a_p, j, k_p))
        table[0, columns], table[1, columns] = x, kind
        table[2:6, columns] = profile
        table[6, columns] = displacement(v0_p, a0_p, j, *profile)
    return count, table


def _newton(member, kind, v0, a0, a, j, k, distance, lo, hi, x):
    """Newton on each case's piece as move._solve_increasing, for _NEWTON_STEPS steps.

    ``member`` (:func:`~lift_kinematics.plan.profile.member_array` or
    :func:`~lift_kinematics.plan.profile.member_vp_array`) gives the members at x and
    their derivatives; x is the start. Each case's steps, bracket and convergence test are
    the scalar routine's, so each case ends where it ends; the cases still iterating are
    dropped from the arrays after every step.

    :return: x per case and a mask of the cases not converged (their x is not used)
    """
    result = np.empty_like(x)
    left = np.arange(x.size)  # the cases still iterating
    fixed = np.stack((kind, v0, a0, a, k, distance))
    for _ in range(_NEWTON_STEPS if x.size >= _VECTOR_MINIMUM else 0):
        x = np.where((lo < x) & (x < hi), x, 0.5 * (lo + hi))
        profile, direction = member(fixed[0], x, fixed[3], j, fixed[4])
        value, slope = displacement(fixed[1], fixed[2], j, *profile, direction)
        value -= fixed[5]
        lo, hi = np.where(value < 0.0, x, lo), np.where(value > 0.0, x, hi)
        step = np.where(slope > 0.0, value / slope, np.inf)
        done = (np.abs(step) <= 2.0 * np.spacing(np.abs(x))) | (
            hi - lo <= 2.0 * np.spacing(np.maximum(np.abs(lo), np.abs(hi)))) | (value == 0.0)
        result[left[done]] = np.where(value == 0.0, x,
                                      np.minimum(np.maximum(x - step, lo), hi))[done]
        more = np.flatnonzero(~done)
        left = left.take(more)
        if left.size < max(_VECTOR_MINIMUM, 1):
            break
        x, lo, hi = (x - step).take(more), lo.take(more), hi.take(more)
        fixed = fixed.take(more, axis=1)
    stuck = np.zeros(result.size, dtype=bool)
    stuck[left] = True
    return result, stuck


def _summaries(v0, a0, j, member):
    """Return, per member, what its duration and extent need, stacked (6, n).

    Rows: the phase times (s) up to where the cruise goes and the three after it, summed
    with the cruise in Motion's order: ``((head + cruise) + t5) + t6) + t7``; then the
    displacements (m) from the start of the local maximum and minimum
    (:func:`_turning_points`), in the member's frame.
    """
    a1, h1, a2, h2 = member
    rising = a1 >= 0.0  # else no cruise: a2/j is the fourth phase, and the last
    last = np.fmax(a2 / j, 0.0)
    summary = np.empty((6, a1.size))
    np.fmax((a1 - a0) / j, 0.0, out=summary[0])
    summary[0] += np.fmax(np.where(rising, h1, (a1 + a2) / j), 0.0)
    summary[0] += np.fmax(np.where(rising, a1 / j, h2), 0.0)
    summary[0] += np.where(rising, 0.0, last)
    summary[1] = summary[3] = np.where(rising, last, 0.0)
    summary[2] = np.where(rising, np.fmax(h2, 0.0), 0.0)
    summary[4:] = _turning_points(v0, a0, j, member)
    return summary


def _turning_points(v0, a0, j, member):
    """Return the displacements (m) from the start where V changes sign, in the up frame.

    :return: the local maximum (0 where V does not cross 0 downwards) and the local minimum
        (0 where V does not cross 0 upwards)
    """
    a1, h1 = member[:2]
    rising = a1 >= 0.0
    lowest_v = np.where(a0 < 0.0, v0 - 0.5 * a0 * a0 / j, v0)  # V where A = 0, phase 1
    up = np.flatnonzero(rising & (lowest_v < 0.0))
    maximum, minimum = np.zeros(v0.size), np.zeros(v0.size)
    v0, a0, a1, h1 = v0[up], a0[up], a1[up], h1[up]
    root = np.sqrt(np.maximum(a0 * a0 - 2.0 * j * v0, 0.0))  # V = 0 in the first phase
    t_down = 2.0 * v0 / (root - a0)  # where V first crosses 0 downwards (if a0 < 0 < v0)
    maximum[up] = np.where((a0 < 0.0) & (v0 > 0.0), t_down * (
        v0 + t_down * (0.5 * a0 + j * t_down / 6.0)), 0.0)
    t_a = (a1 - a0) / j  # the first +j phase, s
    v_a = v0 + 0.5 * t_a * (a0 + a1)
    v_b = v_a + a1 * h1
    t_first = np.minimum(np.where(a0 < 0.0, (root - a0) / j, -2.0 * v0 / (a0 + root)), t_a)
    first = t_first * (v0 + t_first * (0.5 * a0 + j * t_first / 6.0))
    d_a = 0.5 * t_a * (v0 + v_a) - j * t_a * t_a * t_a / 12.0
    t_hold = -v_a / a1
    hold = d_a + t_hold * (v_a + 0.5 * a1 * t_hold)
    root_b = np.sqrt(np.maximum(a1 * a1 + 2.0 * j * v_b, 0.0))  # V = 0 in the -j phase
    t_last = np.minimum(-2.0 * v_b / (a1 + root_b), a1 / j)
    last = d_a + 0.5 * h1 * (v_a + v_b) + t_last * (
        v_b + t_last * (0.5 * a1 - j * t_last / 6.0))
    found = np.where(v_a >= 0.0, first, np.where(v_b >= 0.0, hold, last))
    minimum[up] = np.where(np.isfinite(found), found, 0.0)
    return maximum, minimum


def _broadcast(states, targets):
    """Broadcast the states' fields and the targets: per state (flat), state of each case.

    :return: ``(p0, v0, a0)`` per state, the state of each case (flat indices), the
        targets (flat) and the shape of the cases
    """
    try:
        fields = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in states))
        target = np.asarray(targets, dtype=np.float64)
        shape = np.broadcast_shapes(fields[0].shape, target.shape)
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f'states fields and targets must be numbers or arrays that '
                         f'broadcast: {error}') from None
    which = np.broadcast_to(np.arange(fields[0].size).reshape(fields[0].shape), shape).ravel()
    target = np.broadcast_to(target, shape).ravel()
    return tuple(x.ravel() for x in fields), which, target, shape


def _four_jerk_arrivals(states, targets, limits):
    """Durations (s), lowest and highest positions (m), the targets (m), flat, and the shape.

    Each case is plan_move's own motion (the scalar planner, case by case), so each
    duration and extent is plan_move's to the bit.
    """
    (p0, v0, a0), which, target, shape = _broadcast(states, targets)
    out = np.empty((3, target.size))
    fields = p0.tolist(), v0.tolist(), a0.tolist()
    for case, (state, goal) in enumerate(zip(which.tolist(), target.tolist())):
        try:
            motion = plan_move(MotionState(*(x[state] for x in fields)), goal, limits)
        except ValueError as error:
            index = tuple(int(i) for i in np.unravel_index(case, shape))
            raise ValueError(f'case {index}: {error}') from None
        out[0, case] = motion.duration
        out[1:, case] = motion.extent
    return out, target, shape


def _checked_inputs(states, targets, limits):
    """Broadcast and validate the inputs; raise ValueError naming the first bad case.

    :return: per state (flat): its fields and the limits v (m/s), a (m/s^2) to plan with
        (:func:`~lift_kinematics.plan.profile.planning_limits_array`); the state of each
        case (flat indices), the targets (flat) and the shape of the cases
    """
    if not isinstance(states, MotionState):
        raise TypeError(f'states must be a MotionState, got {type(states).__name__}')
    if type(limits) is not LiftLimits:
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    (p0, v0, a0), which, target, shape = _broadcast(states, targets)
    refused, v, a = planning_limits_array(v0, a0, limits.max_velocity,
                                          limits.max_acceleration, limits.max_jerk)
    bad = refused | ~(np.isfinite(p0) & np.isfinite(v0) & np.isfinite(a0))
    bad_case = bad[which] | ~np.isfinite(target)
    with np.errstate(over='ignore', invalid='ignore'):
        bad_case |= ~np.isfinite(target - p0[which])
    if np.any(bad_case):
        first = int(np.argmax(bad_case))
        index = np.unravel_index(first, shape)
        state = MotionState(*(float(x[which[first]]) for x in (p0, v0, a0)))
        bad_target = float(target[first])
        try:
            checked_state(state, limits)
            message = (f'target {bad_target!r} m must be finite' if
                       not np.isfinite(bad_target) else
                       f'target {bad_target!r} m is too far from position '
                       f'{state.position!r} m for float64')
        except ValueError as error:
            message = str(error)
        raise ValueError(f'case {tuple(int(i) for i in index)}: {message}')
    return (p0, v0, a0, v, a), which, target, shape


def arrival_times(states: MotionState, targets: ArrayLike, limits: LiftLimits,
                  shaft: tuple[float, float] | None = None) -> Arrivals:
    """Time to rest at each target from each state: ``plan_move(...).duration``, vectorised.

    :param states: a :class:`MotionState` whose fields are numbers or arrays (m, m/s,
        m/s^2) that broadcast; e.g. arrays of shape (cars, 1) against targets of shape
        (floors,) give a (cars, floors) result
    :param targets: where to come to rest, m (absolute; broadcasts with the states)
    :param limits: a :class:`LiftLimits`
    :param shaft: ``(low, high)``, the shaft's bounds in m, or None (no bounds)
    :return: an :class:`Arrivals` of arrays of the broadcast shape: each duration equals
        plan_move's to rounding (1e-12 relative), lowest and highest are the extreme
        positions of that motion, ``leaves_shaft`` flags those beyond ``shaft`` by more than
        :data:`lift_kinematics.plan.floors.SHAFT_SLACK_M`
    :raises ValueError: if a state or target is not finite, or the limits cannot be kept
        from a state, or a motion's time overflows float64: the message names the first
        such case (its index in the result) and why
    :raises TypeError: if ``states`` or ``limits`` has the wrong type

    With one-jerk limits the compiled ``_quick_arrival.arrivals`` computes the cases, the
    same floats as :func:`_arrival_times_python` (the reference, which also decides every
    input the compiled loop declines: its errors are arrival_times' errors); without the
    build, and with four-jerk limits, the reference runs.
    """
    if (_quick_arrival is None or type(limits) is not LiftLimits
            or limits._template is not None or not isinstance(states, MotionState)):
        return _arrival_times_python(states, targets, limits, shaft)
    try:
        p0, v0, a0 = (np.asarray(x, dtype=np.float64) for x in states)
        target = np.asarray(targets, dtype=np.float64)
        out = np.empty((3, *np.broadcast(p0, v0, a0, target).shape))
        bounds = None if shaft is None else _shaft_bounds(shaft)
    except (TypeError, ValueError, OverflowError):  # the reference says which and why
        return _arrival_times_python(states, targets, limits, shaft)
    left = _quick_arrival.arrivals(p0, v0, a0, target, _limit_items(limits), out)
    if left < 0:  # a case the reference refuses
        return _arrival_times_python(states, targets, limits, shaft)
    duration, lowest, highest = out[0, ...], out[1, ...], out[2, ...]
    if left:  # condition C from rest: 4 T1, T1 = cbrt((d/2)/j), as journey_durations
        rest = duration < 0.0
        duration[rest] = 4.0 * np.cbrt(-duration[rest])
    if bounds is None:
        leaves = np.zeros(duration.shape, dtype=bool)
    else:
        leaves = (lowest < bounds[0] - SHAFT_SLACK_M) | (highest > bounds[1] + SHAFT_SLACK_M)
    return Arrivals(duration, lowest, highest, leaves)


def _limit_items(limits):
    """Return what ``_quick_arrival.arrivals`` reads of one-jerk ``limits``, a tuple of floats.

    The limits, journey_durations' constants of them, profile.EDGE_RTOL and TARGET_RTOL;
    _quick_arrival.c reads them by position: change both together.
    """
    return (limits.max_velocity, limits.max_acceleration, limits.max_jerk,
            limits._speed_change_distance, limits.full_speed_distance,
            limits.full_acceleration_distance, limits.full_speed_time,
            limits.speed_up_jerk_time, EDGE_RTOL, TARGET_RTOL)


def _shaft_bounds(shaft):
    """Return ``(low, high)`` of ``shaft`` as floats (m), or raise ValueError saying why."""
    try:
        low, high = shaft
    except (TypeError, ValueError):
        raise ValueError(f'shaft must be (low, high) in m, got {shaft!r}') from None
    low, high = _require_finite('shaft low', low), _require_finite('shaft high', high)
    if not low <= high:
        raise ValueError(f'shaft low {low!r} m is above its high {high!r} m')
    return low, high


def _arrival_times_python(states, targets, limits, shaft=None):
    """Compute :func:`arrival_times` with numpy: the reference of ``_quick_arrival.arrivals``.

    test/plan/test_arrival_compiled.py compares the two to the bit.
    """
    four_jerks = type(limits) is LiftLimits and limits._template is not None
    if not four_jerks:
        (p0, v0, a0, v, a), which, target, shape = _checked_inputs(states, targets, limits)
    elif not isinstance(states, MotionState):
        raise TypeError(f'states must be a MotionState, got {type(states).__name__}')
    if shaft is not None:
        low, high = _shaft_bounds(shaft)
    if four_jerks:  # plan_move case by case
        extremes, target, shape = _four_jerk_arrivals(states, targets, limits)
        duration, lowest, highest = extremes
    else:
        # Division by 0 and invalid values only in branches where() sets aside; overflow
        # below.
        with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
            duration, lowest, highest = _arrivals(p0, v0, a0, v, a, which, target, limits)
    overlong = ~np.isfinite(duration)
    if np.any(overlong):
        first = int(np.argmax(overlong))
        raise ValueError(f'case {tuple(int(i) for i in np.unravel_index(first, shape))}: '
                         f'motion to {float(target[first])!r} m takes longer than float64 '
                         'can hold')
    if shaft is None:
        leaves = np.zeros(target.size, dtype=bool)
    else:
        leaves = (lowest < low - SHAFT_SLACK_M) | (highest > high + SHAFT_SLACK_M)
    return Arrivals(*(x.reshape(shape) for x in (duration, lowest, highest, leaves)))


def _family_members(rows, distances, count, table, frames, v, a, j, k):
    """Find the member of move._plan_up for each case, and its cruise time.

    :param rows: the row (a state in a frame) of each case; ``distances``: m in its frame
    :param count, table: what :func:`_points` returns; ``frames``: v0 and a0 per row; ``v``,
        ``a``, ``k``: per row, as in :func:`_points`
    :return: ``(inside, members, cruise)``: the cases short of their row's last point
        (indices; the others are past it, and their member is that point), their members
        (4, n) in that order, and the cruise times (s, 0 but past the last point)
    """
    moved = table[6]
    last = rows * _POINTS + count.take(rows) - 1  # the column of each case's last point
    gap_high = moved.take(last) - distances
    beyond = gap_high < 0.0  # past the last point: cruise at v
    cruise = np.where(beyond, -gap_high / v.take(rows), 0.0)
    inside = np.flatnonzero(~beyond)
    distances, top = distances.take(inside), last.take(inside)
    bottom = rows.take(inside) * _POINTS
    for _ in range(3):  # bisection over at most 8 points, as in move._plan_up
        middle = (bottom + top) // 2
        above = moved.take(middle) >= distances  # its gap >= 0
        split = top - bottom > 1
        top = np.where(split & above, middle, top)
        bottom = np.where(split & ~above, middle, bottom)
    low, high = moved.take(bottom), moved.take(top)
    kinds = table[1]
    on_point = (high == distances) | (low >= distances)
    on_point |= kinds.take(bottom) != kinds.take(top)
    members = table[2:6].take(np.where(low < distances, top, bottom), axis=1)
    # The pieces to solve.
    solve = np.flatnonzero(~on_point)
    r, d, bottom, top = rows.take(inside.take(solve)), distances.take(solve), bottom.take(
        solve), top.take(solve)
    f_lo, f_hi = low.take(solve) - d, high.take(solve) - d
    a_s, k_s = a.take(r), k.take(r)
    kind, x_lo, x_hi = piece_array(
        kinds.take(bottom) != 0.0, table[0].take(bottom), table[0].take(top),
        table[2:6].take(bottom, axis=1), table[2:6].take(top, axis=1), a_s, j, k_s)
    v0_s, a0_s = frames[0].take(r), frames[1].take(r)
    peak = kind == VP
    for cases, member in ((np.flatnonzero(peak), member_vp_array),
                          (np.flatnonzero(~peak), member_array)):
        if not cases.size:
            continue
        lo, hi, low_gap, high_gap = (y.take(cases) for y in (x_lo, x_hi, f_lo, f_hi))
        if member is member_vp_array:  # a quadratic in vp: Newton starts from its root
            quadratic = 1.0 / a_s.take(cases)
            width = hi - lo
            slope = (high_gap - low_gap) / width - quadratic * width
            x = lo - 2.0 * low_gap / (
                slope + np.sqrt(slope * slope - 4.0 * quadratic * low_gap))
        else:  # from the secant point
            x = lo - low_gap * (hi - lo) / (high_gap - low_gap)
        c_kind, c_a, c_k = kind.take(cases), a_s.take(cases), k_s.take(cases)
        x, stuck = _newton(member, c_kind, v0_s.take(cases), a0_s.take(cases), c_a, j, c_k,
                           d.take(cases), lo, hi, x)
        members[:, solve.take(cases)] = member(c_kind, x, c_a, j, c_k)[0]
        for case in cases[stuck].tolist():
            # The scalar solver on the same bracket: plan_move's own result for this case.
            given = (float(y[case]) for y in (x_lo, x_hi, f_lo, f_hi, v0_s, a0_s, d, a_s))
            members[:, solve[case]] = solve_piece(int(kind[case]), *given, j, float(k_s[case]))
    return inside, members, cruise


def _arrivals(p0, v0, a0, v, a, which, target, limits):
    """Return durations (s), lowest and highest positions (m) of the cases, flat.

    ``p0``, ``v0``, ``a0`` and the limits ``v``, ``a`` to plan with (widened by rounding at
    the edge): per state; ``which``: the state of each case.
    """
    j = limits.max_jerk
    n = v0.size
    frames = np.concatenate((v0, -v0)), np.concatenate((a0, -a0))  # up, then down
    vn_f, k_f = family_constants_array(*frames, j)
    stop = stop_profile_array(a0, a, j, vn_f[:n], k_f[:n])
    stop_distance = displacement(v0, a0, j, *stop)
    v_f, a_f = np.concatenate((v, v)), np.concatenate((a, a))
    count, table = _points(*frames, v_f, a_f, j, vn_f, k_f)
    # Per case.
    start = p0.take(which)
    distance = target - start
    rest = ((v0 == 0.0) & (a0 == 0.0)).take(which)
    reach = stop_distance.take(which)
    at_stop = ~rest & (np.abs(distance - reach) <= TARGET_RTOL * np.maximum(
        np.maximum(np.abs(start), np.abs(target)), np.abs(reach)))
    moving = np.flatnonzero(~rest & ~at_stop)
    behind = np.zeros(target.size, dtype=bool)
    behind[moving] = distance.take(moving) < reach.take(moving)
    rows = which.take(moving) + n * behind.take(moving)
    d = distance.take(moving)
    inside, found, cruise = _family_members(
        rows, np.where(behind.take(moving), -d, d), count, table, frames, v_f, a_f, j, k_f)
    # The members whose durations and extent are needed: the last point of each row (the
    # cases beyond it), the shortest stop of each state, rest (zeros), then the others.
    slot = np.full(target.size, 3 * n)  # at rest
    slot[at_stop] = 2 * n + which[at_stop]
    slot_moving = rows.copy()
    slot_moving[inside] = 3 * n + 1 + np.arange(inside.size)
    slot[moving] = slot_moving
    last = np.arange(2 * n) * _POINTS + count - 1
    summary = _summaries(
        np.concatenate((frames[0], v0, [0.0], frames[0].take(rows.take(inside)))),
        np.concatenate((frames[1], a0, [0.0], frames[1].take(rows.take(inside)))), j,
        np.concatenate((table[2:6].take(last, axis=1), stop, np.zeros((4, 1)), found),
                       axis=1))
    duration, *after, rises, dips = summary.take(slot, axis=1)
    duration[moving] += cruise
    for phase in after:
        duration += phase
    duration[rest] = journey_durations(np.abs(distance[rest]), limits)
    sign = np.where(behind, -1.0, 1.0)
    rises *= sign
    rises += start
    dips *= sign
    dips += start
    lowest = np.minimum(np.minimum(start, target), np.minimum(rises, dips))
    highest = np.maximum(np.maximum(start, target), np.maximum(rises, dips))
    return duration, lowest, highest


try:  # the compiled loop, which setup.py builds; without it, the reference above
    from lift_kinematics.plan import _quick_arrival
except ImportError:  # a source tree used without a build
    _quick_arrival = None  # type: ignore[assignment]
