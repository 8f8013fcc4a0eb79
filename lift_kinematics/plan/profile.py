"""The family of time-optimal profiles to rest, piece by piece, for floats and for arrays.

The motion model of :mod:`lift_kinematics.plan.move` (its docstring describes the family):
from a state (v0, a0) under the limits v (m/s), a (m/s^2), j (m/s^3), in the up frame, the
jerk pattern +j (a0 -> a1), 0 at a1, -j (a1 -> -a2), 0 at -a2, +j (-a2 -> 0), with a cruise
at +v where A crosses 0 when the peak velocity vp reaches v. A member of the family is the
tuple (a1, h1, a2, h2): the two peak accelerations (m/s^2) and the times held at them (s).

Each piece of the model is here twice, side by side: a scalar form on floats (``name``, for
:func:`~lift_kinematics.plan.move.plan_move`, where a numpy call per operation would cost more
than the whole plan) and a vectorised form on float64 arrays that broadcast (``name_array``,
for :func:`~lift_kinematics.plan.arrival.arrival_times` and the arrays of
:func:`~lift_kinematics.plan.move.stopping_position`), which does the same float operations
element by element, so that both end on the same bits (test/plan/test_profile.py compares
them). :func:`displacement` is one form for both. A change of the motion model is made here,
to both forms of each piece.
"""

import math
from typing import overload

import numpy as np

# Relative slack on the limits for a start state: rounding puts a state taken from a running
# motion up to a few ulps beyond the edge it rides on.
EDGE_RTOL = 1e-12
_EDGE = 1.0 + EDGE_RTOL

# A target this close (relative to the positions involved) to the stopping point is the
# stopping point: beyond it the time-optimal profile grows like the square or cube root of
# the distance, so rounding of the inputs would otherwise add a tiny extra move.
TARGET_RTOL = 1e-12

# The pieces of the family between two points where a limit starts or stops binding, by the
# variable Newton solves for: u = a1 + a2 (a2 < a on the hyperbola a1^2 - a2^2 = k); a1 (a1 < a);
# a2 (a1 = a, a2 < a); vp (a1 = a2 = a).
U, A1, A2, VP = 0, 1, 2, 3

# The types of the two forms. A member (a1, h1, a2, h2) in m/s^2, s, m/s^2, s, or its rate of
# change (per unit of the piece's variable) as floats; Floats: a float or an array of them,
# as the vectorised forms take a limit (one for all, or one per element).
Member = tuple[float, float, float, float]
Floats = float | np.ndarray
Members = tuple[Floats, Floats, Floats, Floats]
Rates = tuple[Floats | None, Floats, Floats | None, Floats]  # None: see displacement


def planning_limits(v0: float, a0: float, v: float, a: float, j: float) -> tuple[float, float]:
    """Return the limits v (m/s), a (m/s^2) to plan from (v0, a0) with, or say why not.

    The limits are kept from (v0, a0) if |v0| <= v, |a0| <= a and |vn| <= v (vn: the velocity
    where the jerk brings a0 to 0, :func:`family_constants`), each to a relative
    :data:`EDGE_RTOL`; within it they are widened to |v0|, |vn| and |a0|.

    :raises ValueError: naming the limit that cannot be kept
    """
    vn = v0 + 0.5 * a0 * abs(a0) / j  # as family_constants, before its rounding to 0
    if abs(v0) > v * _EDGE:
        raise ValueError(f'velocity {v0!r} m/s exceeds max_velocity {v!r} m/s')
    if abs(a0) > a * _EDGE:
        raise ValueError(f'acceleration {a0!r} m/s^2 exceeds max_acceleration {a!r} m/s^2')
    if abs(vn) > v * _EDGE:
        raise ValueError(
            f'acceleration {a0!r} m/s^2 at velocity {v0!r} m/s carries the speed to '
            f'{abs(vn)!r} m/s before max_jerk {j!r} m/s^3 can bring it to 0: beyond '
            f'max_velocity {v!r} m/s')
    return max(v, abs(v0), abs(vn)), max(a, abs(a0))


def planning_limits_array(v0: np.ndarray, a0: np.ndarray, v: float, a: float,
                          j: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return :func:`planning_limits` element by element: ``(refused, v, a)``.

    ``refused`` (bool) marks the states it raises for (finite ones; a NaN is refused by
    nothing here), ``v`` and ``a`` are the limits it returns (meaningless where refused).
    """
    vn = v0 + 0.5 * a0 * np.abs(a0) / j
    speed, reach, grip = np.abs(v0), np.abs(vn), np.abs(a0)
    refused = speed > v * _EDGE
    refused |= grip > a * _EDGE
    refused |= reach > v * _EDGE
    return refused, np.maximum(v, np.maximum(speed, reach)), np.maximum(a, grip)


def family_constants(v0: float, a0: float, j: float) -> tuple[float, float]:
    """Return vn (m/s) and k = a1^2 - a2^2 (m^2/s^4) of the up-frame family from (v0, a0).

    vn = v0 + a0*|a0|/(2j) is the velocity where a0 first reaches 0 when the jerk only brings
    it to 0. vn within rounding of 0 is taken as 0: states in the last jerk phase of a motion
    sit there, and vn a few ulps off 0 would call for an acceleration bump of size
    sqrt(|vn|*j) before rest. With no constant-acceleration phases the velocity ends at 0 if
    a1^2 - a2^2 = k = max(a0, 0)^2 - j*vn.
    """
    vn = v0 + 0.5 * a0 * abs(a0) / j
    if abs(vn) <= EDGE_RTOL * (abs(v0) + 0.5 * a0 * a0 / j):
        vn = 0.0
    return vn, (a0 * a0 if a0 > 0.0 else 0.0) - j * vn


def family_constants_array(v0: np.ndarray, a0: np.ndarray,
                           j: float) -> tuple[np.ndarray, np.ndarray]:
    """Return :func:`family_constants` element by element: arrays vn (m/s) and k (m^2/s^4)."""
    vn = v0 + 0.5 * a0 * np.abs(a0) / j
    vn = np.where(np.abs(vn) <= EDGE_RTOL * (np.abs(v0) + 0.5 * a0 * a0 / j), 0.0, vn)
    return vn, np.maximum(a0, 0.0) ** 2 - j * vn


def deceleration(vp: float, a: float, j: float) -> tuple[float, float]:
    """Peak |A| (m/s^2) and constant-deceleration time (s) from (vp >= 0, 0) to rest."""
    if vp * j <= a * a:
        return math.sqrt(vp * j), 0.0
    return a, vp / a - a / j


def deceleration_array(vp: np.ndarray, a: Floats, j: float) -> tuple[np.ndarray, np.ndarray]:
    """Return :func:`deceleration` element by element (vp >= 0)."""
    rate = vp * j
    limited = rate > a * a
    return (np.where(limited, a, np.sqrt(np.minimum(rate, a * a))),
            np.where(limited, vp / a - a / j, 0.0))


def at_a1(a1: float, a: float, j: float, k: float) -> Member:
    """Return the family member with a1 (m/s^2) below the limit."""
    a2 = math.sqrt(max(a1 * a1 - k, 0.0))
    if a2 <= a:
        return a1, 0.0, a2, 0.0
    peak = (a1 * a1 - k) / j  # the velocity where A would cross 0
    return a1, 0.0, a, max(peak / a - a / j, 0.0)


def at_a1_array(a1: np.ndarray, a: Floats, j: float, k: Floats) -> Members:
    """Return :func:`at_a1` element by element: the members (a1, h1, a2, h2), arrays."""
    squared = a1 * a1 - k
    a2 = np.sqrt(np.maximum(squared, 0.0))
    held = a2 > a
    return (a1, np.zeros_like(a1), np.where(held, a, a2),
            np.where(held, np.maximum(squared / j / a - a / j, 0.0), 0.0))


def at_peak(vp: float, a: float, j: float, k: float) -> Member:
    """Return the family member with a1 = a and peak velocity vp (m/s)."""
    h1 = max((vp - (a * a - k) / j) / a, 0.0)
    a2, h2 = deceleration(vp, a, j)
    return a, h1, a2, h2


def at_peak_array(vp: np.ndarray, a: Floats, j: float, k: Floats) -> Members:
    """Return :func:`at_peak` element by element: the members (a1, h1, a2, h2)."""
    a2, h2 = deceleration_array(vp, a, j)
    return a, np.maximum((vp - (a * a - k) / j) / a, 0.0), a2, h2


def stop_profile(a0: float, a: float, j: float, vn: float, k: float) -> Member:
    """Return the shortest stop from (v0, a0) in the up frame, as a family member.

    ``vn``, ``k``: :func:`family_constants` of (v0, a0). With vn >= 0 the car brakes at
    once (a1 = a0, no first +j phase), else +j takes A to a1 and -j back to 0 at rest.
    """
    if vn >= 0.0:  # brake at once: no first +j phase
        a2, h2 = deceleration(vn + min(a0, 0.0) ** 2 / j, a, j)
        return a0, 0.0, a2, h2
    if k <= a * a:  # +j to a1, -j to 0 ends at rest
        return math.sqrt(k), 0.0, 0.0, 0.0
    return a, max((k - a * a) / (j * a), 0.0), 0.0, 0.0


def stop_profile_array(a0: np.ndarray, a: Floats, j: float, vn: np.ndarray,
                       k: np.ndarray) -> Members:
    """Return :func:`stop_profile` element by element: the members (a1, h1, a2, h2).

    Where vn < 0 the deceleration is of vp = 0: a2 = h2 = 0 as there; where it holds a1 = a
    the hold is > 0 as there.
    """
    brake = vn >= 0.0
    a2, h2 = deceleration_array(np.where(brake, vn + np.minimum(a0, 0.0) ** 2 / j, 0.0), a, j)
    limit = a * a
    held = ~brake & (k > limit)
    a1 = np.where(brake, a0, np.where(held, a, np.sqrt(np.clip(k, 0.0, limit))))
    return a1, np.where(held, (k - limit) / (j * a), 0.0), a2, h2


@overload
def displacement(v0: float, a0: float, j: float, a1: float, h1: float, a2: float,
                 h2: float) -> float: ...


@overload
def displacement(v0: float, a0: float, j: float, a1: float, h1: float, a2: float, h2: float,
                 direction: Member) -> tuple[float, float]: ...


@overload
def displacement(v0: np.ndarray, a0: np.ndarray, j: float, a1: Floats, h1: Floats,
                 a2: Floats, h2: Floats) -> np.ndarray: ...


@overload
def displacement(v0: np.ndarray, a0: np.ndarray, j: float, a1: Floats, h1: Floats,
                 a2: Floats, h2: Floats, direction: Rates) -> tuple[np.ndarray, np.ndarray]: ...


def displacement(v0, a0, j, a1, h1, a2, h2, direction=None):  # typed by the overloads above
    """Displacement (m) of the up-frame profile without its cruise (floats or arrays).

    Phases +j (a0 -> a1), hold a1 for h1, -j (a1 -> -a2), hold -a2 for h2, +j (-a2 -> 0);
    velocities forward from v0 up to the -j phase, backward from rest after it. Each phase
    of constant jerk J, length T moves T*(v_start + v_end)/2 - J*T^3/12.

    Given ``direction``, the rate of change of the member (a1, h1, a2, h2), return the
    displacement and its derivative along ``direction`` (m per unit). ``direction`` with
    None for both peak accelerations (the holds alone move, as in the piece VP) skips their
    terms: fewer operations, and the same derivative to the bit as rates of 0 unless a
    skipped term overflows (0 times inf is NaN; limits some 1e150 apart).
    """
    t_a = (a1 - a0) / j  # s, the first +j phase
    v_a = v0 + 0.5 * t_a * (a0 + a1)  # m/s after it
    v_b = v_a + a1 * h1  # m/s after the hold at a1
    t_m = (a1 + a2) / j  # s, the -j phase
    t_g = a2 / j  # s, the last +j phase
    v_f = 0.5 * a2 * t_g  # m/s before it
    v_e = v_f + a2 * h2  # m/s before the hold at -a2
    moved = (
        0.5 * t_a * (v0 + v_a) - j * t_a * t_a * t_a / 12.0 + 0.5 * h1 * (v_a + v_b)
        + 0.5 * t_m * (v_b + v_e) + j * t_m * t_m * t_m / 12.0 + 0.5 * h2 * (v_e + v_f)
        + 0.5 * t_g * v_f - j * t_g * t_g * t_g / 12.0)
    if direction is None:
        return moved
    da1, dh1, da2, dh2 = direction
    if da1 is None and da2 is None:
        return moved, (v_b + 0.5 * t_m * a1) * dh1 + (v_e + 0.5 * t_m * a2) * dh2
    shared = 0.5 * (v_b + v_e) / j + 0.25 * t_m * t_m
    d_a1 = (0.5 * (v0 + v_a + t_a * a1) / j - 0.25 * t_a * t_a + h1 * (a1 / j + 0.5 * h1)
            + shared + 0.5 * t_m * (a1 / j + h1))
    d_a2 = (shared + 0.5 * t_m * (a2 / j + h2) + h2 * (a2 / j + 0.5 * h2)
            + 0.5 * (v_f + t_g * a2) / j - 0.25 * t_g * t_g)
    return moved, (d_a1 * da1 + (v_b + 0.5 * t_m * a1) * dh1 + d_a2 * da2
                   + (v_e + 0.5 * t_m * a2) * dh2)


def piece(on_peak: bool, x_low: float, x_high: float, low: Member, high: Member, a: float,
          j: float, k: float) -> tuple[int, float, float]:
    """Return the piece between two points of one kind: ``(kind, x_low, x_high)``.

    :param on_peak: the points are peak points (a1 = a, x = vp), else a1 points (x = a1 < a)
    :param x_low, x_high: the points' x; ``low``, ``high``: their members (a1, h1, a2, h2)
    :return: the piece (:data:`U`, :data:`A1`, :data:`A2` or :data:`VP`) and its ends in the
        piece's own variable: smooth where a square root would not be (a2 = sqrt(a1^2 - k)
        is not at a2 = 0, but a1 and a2 are in u = a1 + a2; vp = a2^2/j while a2 < a)
    """
    middle = 0.5 * (x_low + x_high)
    if not on_peak:
        if k > 0.0 and x_low >= 0.0 and middle * middle - k < a * a:
            return U, low[0] + low[2], high[0] + high[2]
        return A1, x_low, x_high
    if middle * j < a * a:
        return A2, low[2], high[2]
    return VP, x_low, x_high


def piece_array(on_peak: np.ndarray, x_low: np.ndarray, x_high: np.ndarray, low: np.ndarray,
                high: np.ndarray, a: np.ndarray, j: float,
                k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return :func:`piece` element by element: arrays of kinds and of the ends."""
    middle = 0.5 * (x_low + x_high)
    kind = np.where(on_peak, np.where(middle * j < a * a, A2, VP),
                    np.where((k > 0.0) & (x_low >= 0.0) & (middle * middle - k < a * a),
                             U, A1))
    u, a2 = kind == U, kind == A2
    return (kind, np.where(u, low[0] + low[2], np.where(a2, low[2], x_low)),
            np.where(u, high[0] + high[2], np.where(a2, high[2], x_high)))


def member_u(u: float, a: float, j: float, k: float) -> tuple[Member, Member]:
    """Return the member at u = a1 + a2 (piece U) and its derivative with respect to u."""
    ratio = k / (u * u)
    return ((0.5 * (u + k / u), 0.0, max(0.5 * (u - k / u), 0.0), 0.0),
            (0.5 - 0.5 * ratio, 0.0, 0.5 + 0.5 * ratio, 0.0))


def member_a1(a1: float, a: float, j: float, k: float) -> tuple[Member, Member]:
    """Return the member at a1 (piece A1) and its derivative with respect to a1."""
    profile = at_a1(a1, a, j, k)
    if profile[3] > 0.0:  # a2 = a, held for (a1^2 - k)/(j*a) - a/j
        return profile, (1.0, 0.0, 0.0, 2.0 * a1 / (j * a))
    return profile, (1.0, 0.0, a1 / profile[2] if profile[2] > 0.0 else 0.0, 0.0)


def member_a2(a2: float, a: float, j: float, k: float) -> tuple[Member, Member]:
    """Return the member at a2 (piece A2: a1 = a, vp = a2^2/j) and its derivative in a2."""
    return ((a, max((a2 * a2 - a * a + k) / (j * a), 0.0), a2, 0.0),
            (0.0, 2.0 * a2 / (j * a), 1.0, 0.0))


def member_vp(vp: float, a: float, j: float, k: float) -> tuple[Member, Member]:
    """Return the member at vp (piece VP: a1 = a2 = a) and its derivative in vp.

    Both holds grow as vp/a, the displacement as vp^2/a; the peak accelerations stay.
    """
    rate = 1.0 / a
    return at_peak(vp, a, j, k), (0.0, rate, 0.0, rate)


# The member of each piece, by its kind.
MEMBERS = (member_u, member_a1, member_a2, member_vp)


def member_array(kind: np.ndarray, x: np.ndarray, a: np.ndarray, j: float,
                 k: np.ndarray) -> tuple[Members, Rates]:
    """Return the members at x of pieces U, A1 or A2 (by ``kind``) and their derivatives.

    :func:`member_u`, :func:`member_a1` and :func:`member_a2` element by element.
    """
    below = at_a1_array(x, a, j, k)
    kind_u, kind_a1, kind_a2 = kind == U, kind == A1, kind == A2
    ratio = k / (x * x)
    held = 2.0 * x / (j * a)  # the rate of a hold at a growing as x^2/(j a)
    a1 = np.where(kind_u, 0.5 * (x + k / x), np.where(kind_a1, x, a))
    h1 = np.where(kind_a2, np.maximum((x * x - a * a + k) / (j * a), 0.0), 0.0)
    a2 = np.where(kind_u, np.maximum(0.5 * (x - k / x), 0.0), np.where(kind_a1, below[2], x))
    a1_held = kind_a1 & (below[3] > 0.0)
    h2 = np.where(kind_a1, below[3], 0.0)
    d_a1 = np.where(kind_u, 0.5 - 0.5 * ratio, np.where(kind_a1, 1.0, 0.0))
    d_a2 = np.where(kind_u, 0.5 + 0.5 * ratio, np.where(
        kind_a1, np.where(a1_held | (below[2] <= 0.0), 0.0, x / below[2]), 1.0))
    return (a1, h1, a2, h2), (d_a1, np.where(kind_a2, held, 0.0), d_a2,
                              np.where(a1_held, held, 0.0))


def member_vp_array(kind: np.ndarray, x: np.ndarray, a: np.ndarray, j: float,
                    k: np.ndarray) -> tuple[Members, Rates]:
    """Return :func:`member_vp` element by element (``kind``, all VP, as in member_array).

    The peak accelerations' rates are None, not 0: :func:`displacement` skips their terms,
    the same derivative to the bit while those terms are finite.
    """
    rate = 1.0 / a
    return at_peak_array(x, a, j, k), (None, rate, None, rate)
