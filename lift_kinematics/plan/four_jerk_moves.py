"""Four-jerk motion from a moving state to rest: which jerk each phase uses, and the plan.

The rule (docs/four_jerks.md, "From a moving state"). Each phase of constant jerk is named by
what it does to the acceleration A in the frame of the direction of travel (the sign of the
velocity, or of A at V = 0):

- A rises while A >= 0 (speeding up harder): j1 (``jerk_start``);
- A falls while A > 0 (toward the cruise, or toward braking): j2 (``jerk_end_accel``);
- A falls while A <= 0 (the start of braking, braking harder): j3 (``jerk_start_decel``);
- A rises while A < 0 (easing the braking, the final approach): j4 (``jerk_stop``);

with A <= a (``max_acceleration``) while A > 0 and -A <= b (``max_deceleration``) while
A < 0, |V| <= v. A phase that would cross A = 0 is two phases, split there.

In the travel frame (V >= 0) from (v0, a0) the motion to rest at a target at or beyond the
stopping point is one member of the family

    a0 >= 0:  +j1 (a0 -> a1), hold a1, -j2 (a1 -> 0), cruise at v, -j3, hold -b, +j4
    a0 < 0:   +j4 (a0 -> a1 <= 0), -j3 (a1 -> -a2), hold -a2, +j4 (-a2 -> 0), or
              +j4 (a0 -> 0), then as a0 = 0 from the velocity vn4 = v0 - a0^2/(2 j4)

parametrised by the peak speed vp (the speed where A crosses 0 downward, at most v), or by
a1 in [a0, 0] while the car only eases its braking; the slow-down from (vp, 0) is the
rest-to-rest template's (:class:`~lift_kinematics.plan.four_jerks.SpeedChange` (j4, j3, b)).
The displacement grows along the family from the shortest stop (vp = vn2 = v0 + a0^2/(2 j2)
for a0 >= 0, a1 = a0 for a0 < 0), so the target's member is the root of an increasing
function, found by a bracketed solver to the last float step (:func:`_root`). A target
behind the stopping point is a reversal: the shortest stop, then the four-jerk journey from
rest there (``plan_journey``, its own j1..j4 in the new direction). A state braking so hard
that V reaches 0 before A does (vn4 < 0: it cannot stop without reversing) first eases its
braking with +j4 until V = 0, and is then planned from there in the new direction.

Time-optimal means within this template: no motion of this shape, each phase with the jerk
the rule names and the limits kept, reaches the target at rest sooner. It is not the global
optimum under a single jerk bound. Phases are returned as :class:`~lift_kinematics.plan.
move.Motion` takes them, (length s, jerk, A at start, forward, exact V or None), signed.
States within a relative 1e-12 of a limit are planned as on it (the limits are widened to
the state's own), as the one-jerk planner does. SI, float64.
"""

import math
from typing import NamedTuple

from lift_kinematics.plan.four_jerks import SpeedChange
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.plan.profile import EDGE_RTOL, TARGET_RTOL

_EDGE = 1.0 + EDGE_RTOL
# Most steps of _root: a step that is not the secant's halves the bracket.
_MAX_STEPS = 2200


class Frame(NamedTuple):
    """The limits to plan one state with, in its travel frame (widened by rounding)."""

    v: float  # m/s
    a: float  # m/s^2, while A > 0
    b: float  # m/s^2, while A < 0
    j1: float  # m/s^3
    j2: float
    j3: float
    j4: float
    up: SpeedChange  # (j1, j2, a)
    down: SpeedChange  # (j4, j3, b), the slow-down read backwards from rest


def travel_sign(v0: float, a0: float) -> float:
    """+1 or -1: the direction of travel, the sign of v0, else of a0 (+1 at rest)."""
    if v0 != 0.0:
        return math.copysign(1.0, v0)
    return -1.0 if a0 < 0.0 else 1.0


def travel_state(v0: float, a0: float) -> tuple[float, float]:
    """(v0, a0) in the travel frame (:func:`travel_sign`): v0 >= 0."""
    sign = travel_sign(v0, a0)
    return sign * v0, sign * a0


def _ease_velocity(v0, a0, j4):
    """vn4 (m/s): V where +j4 brings a0 < 0 to 0, rounded to 0 within EDGE_RTOL."""
    vn = v0 - 0.5 * a0 * a0 / j4
    return 0.0 if abs(vn) <= EDGE_RTOL * (v0 + 0.5 * a0 * a0 / j4) else vn


def frame(v0: float, a0: float, limits: LiftLimits, turned: bool = False) -> Frame:
    """Return the Frame of the travel-frame state (v0 >= 0, a0), or say why not.

    ``turned``: a state at V = 0 after a reversing brake (:func:`plan`): A up to b accepted.

    :raises ValueError: naming the limit the state cannot keep (beyond rounding)
    """
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    j1, j2, j3, j4 = limits.jerks
    if v0 > v * _EDGE:
        raise ValueError(f'velocity {v0!r} m/s exceeds max_velocity {v!r} m/s')
    if a0 > (max(a, b) if turned else a) * _EDGE:
        raise ValueError(f'acceleration {a0!r} m/s^2 exceeds max_acceleration {a!r} m/s^2')
    if -a0 > b * _EDGE:
        raise ValueError(f'deceleration {-a0!r} m/s^2 exceeds max_deceleration {b!r} m/s^2')
    reach = v0 + 0.5 * a0 * a0 / j2 if a0 > 0.0 else v0
    if reach > v * _EDGE:
        raise ValueError(
            f'acceleration {a0!r} m/s^2 at velocity {v0!r} m/s carries the speed to '
            f'{reach!r} m/s before jerk_end_accel {j2!r} m/s^3 can bring it to 0: beyond '
            f'max_velocity {v!r} m/s')
    v_w, a_w, b_w = max(v, v0, reach), max(a, a0), max(b, -a0)
    template = limits._template
    assert template is not None  # four-jerk limits
    up = template.up if a_w == a else SpeedChange.of(j1, j2, a_w)
    down = template.down if b_w == b else SpeedChange.of(j4, j3, b_w)
    return Frame(v_w, a_w, b_w, j1, j2, j3, j4, up, down)


def _forward(v, phases):
    """Displacement (m) and end V (m/s) of ``phases`` (T, J, A at start) from V = ``v``."""
    moved = 0.0
    for length, jerk, acceleration in phases:
        end = v + length * (acceleration + 0.5 * jerk * length)
        moved += 0.5 * length * (v + end) - jerk * length * length * length / 12.0
        v = end
    return moved, v


def _reach(v0, a0, vp, fr):
    """Phases (T, J, A at start) from (v0, a0 >= 0) to (vp, 0): +j1, hold, -j2."""
    gain = vp - v0
    a1 = math.sqrt(max((gain + 0.5 * a0 * a0 / fr.j1) / fr.up.k, 0.0))
    hold = 0.0
    if a1 >= fr.a:
        a1 = fr.a
        hold = max((gain - 0.5 * (a1 * a1 - a0 * a0) / fr.j1 - 0.5 * a1 * a1 / fr.j2) / a1, 0.0)
    a1 = max(a1, a0)
    return [((a1 - a0) / fr.j1, fr.j1, a0), (hold, 0.0, a1), (a1 / fr.j2, -fr.j2, a1)]


def _slow_down(vp, fr):
    """Phases (T, J, A at start) of the slow-down from (vp, 0) to rest: -j3, hold, +j4."""
    t7, t6, t5, peak = fr.down.phases(vp, math.sqrt(vp))
    return [(t5, -fr.j3, 0.0), (t6, 0.0, -peak), (t7, fr.j4, -peak)]


def _brake(v1, a1, fr):
    """Phases from (v1, a1 <= 0) braking at once: -j3 (a1 -> -a2), hold -a2, +j4 (-a2 -> 0)."""
    vq = max(v1 + 0.5 * a1 * a1 / fr.j3, 0.0)  # the slow-down's peak speed the state is on
    t7, t6, _, peak = fr.down.phases(vq, math.sqrt(vq))
    peak = max(peak, -a1)
    return [((peak + a1) / fr.j3, -fr.j3, a1), (t6, 0.0, -peak), (peak / fr.j4, fr.j4, -peak)]


def _backward(phases):
    """Displacement (m) of ``phases`` (T, J, A at start) ending at rest, and V at their start."""
    moved, v = 0.0, 0.0
    for length, jerk, acceleration in reversed(phases):
        end_a = acceleration + jerk * length
        start = v - 0.5 * length * (acceleration + end_a)
        moved += 0.5 * length * (start + v) - jerk * length * length * length / 12.0
        v = start
    return moved, v


class Member(NamedTuple):
    """A family member: its phases before the junction (forward) and after it (backward)."""

    forward: list  # (T, J, A at start), chained from the state
    cruise: float  # s at vp (> 0 only at vp = v)
    peak: float  # vp, m/s (the cruise speed), or -1.0 for a member without a peak
    backward: list  # (T, J, A at start), ending at rest


def _member_vp(v0, a0, vp, fr):
    """Return the member of peak speed ``vp`` (m/s): (a0 < 0: +j4 to 0), reach, slow-down."""
    if a0 < 0.0:
        ease = [(-a0 / fr.j4, fr.j4, a0)]
        v0, a0 = _ease_velocity(v0, a0, fr.j4), 0.0
    else:
        ease = []
    return Member(ease + _reach(v0, a0, vp, fr), 0.0, vp, _slow_down(vp, fr))


def _member_a1(v0, a0, a1, fr):
    """Return the member easing the braking a0 -> a1 <= 0 with +j4, then braking (no peak)."""
    ease = [((a1 - a0) / fr.j4, fr.j4, a0)]
    # >= vn4 >= 0 but for rounding; at a1 = 0 it is vn4 as _member_vp has it
    v1 = _ease_velocity(v0, a0, fr.j4) if a1 == 0.0 else max(
        v0 + 0.5 * (a1 - a0) / fr.j4 * (a0 + a1), 0.0)
    return Member(ease, 0.0, -1.0, _brake(v1, a1, fr))


def displacement(v0: float, member: Member) -> float:
    """Displacement (m) of ``member`` from speed ``v0`` (cruise included)."""
    moved = _forward(v0, member.forward)[0] + _backward(member.backward)[0]
    return moved + member.cruise * member.peak if member.cruise > 0.0 else moved


def _root(function, lo, hi, f_lo, f_hi):
    """Return x in [lo, hi] where the increasing ``function`` crosses 0, to the last bits.

    f_lo = function(lo) < 0 < f_hi = function(hi). Secant steps (Illinois: the end kept
    twice has its value halved) kept inside the bracket, which shrinks with every
    evaluation; a bisection when a step would leave it or when two steps did not halve it;
    done when the value is 0 or no float is left strictly inside the bracket (then the end
    of the smaller |value|). At most ``_MAX_STEPS`` evaluations (bisection alone needs
    fewer than 2100 on any bracket of floats), never a blind iteration.
    """
    kept, width, slow = 0, hi - lo, 0
    w_lo, w_hi = f_lo, f_hi
    for _ in range(_MAX_STEPS):
        x = lo - w_lo * (hi - lo) / (w_hi - w_lo)
        if slow >= 2 or not lo < x < hi:
            x, slow = 0.5 * (lo + hi), 0
            if not lo < x < hi:
                x = lo + 0.5 * (hi - lo)
                if not lo < x < hi:
                    return lo if -f_lo <= f_hi else hi
        value = function(x)
        if value == 0.0:
            return x
        if value < 0.0:
            lo, f_lo, w_lo = x, value, value
            w_hi = 0.5 * w_hi if kept == -1 else f_hi
            kept = -1
        else:
            hi, f_hi, w_hi = x, value, value
            w_lo = 0.5 * w_lo if kept == 1 else f_lo
            kept = 1
        slow = slow + 1 if hi - lo > 0.5 * width else 0
        width = min(width, hi - lo)
    return lo if -f_lo <= f_hi else hi


def stop_member(v0: float, a0: float, fr: Frame) -> Member:
    """Return the shortest stop from the travel-frame state (v0 >= 0, a0; vn4 >= 0 if a0 < 0)."""
    if a0 >= 0.0:
        vn = v0 + 0.5 * a0 * a0 / fr.j2
        return Member([(a0 / fr.j2, -fr.j2, a0)], 0.0, vn, _slow_down(vn, fr))
    if _ease_velocity(v0, a0, fr.j4) == 0.0:  # on the final approach: +j4 to rest
        return Member([], 0.0, -1.0, [(-a0 / fr.j4, fr.j4, a0)])
    return Member([], 0.0, -1.0, _brake(v0, a0, fr))


def move_member(v0: float, a0: float, distance: float, stop_distance: float,
                fr: Frame) -> Member:
    """Return the family member moving ``distance`` m > ``stop_distance`` (travel frame)."""
    if a0 < 0.0:
        gap_zero = displacement(v0, _member_a1(v0, a0, 0.0, fr)) - distance
        if gap_zero >= 0.0:  # the car only eases its braking: a1 in [a0, 0]
            if gap_zero == 0.0:
                return _member_a1(v0, a0, 0.0, fr)
            a1 = _member_root(False, v0, a0, distance, a0, 0.0, stop_distance - distance,
                              gap_zero, fr)
            return _member_a1(v0, a0, a1, fr)
        low, gap_low = _ease_velocity(v0, a0, fr.j4), gap_zero
    else:
        low, gap_low = v0 + 0.5 * a0 * a0 / fr.j2, stop_distance - distance
    top = _member_vp(v0, a0, max(fr.v, low), fr)
    gap_top = displacement(v0, top) - distance
    if gap_top <= 0.0:  # full speed: cruise for the rest
        return top._replace(cruise=-gap_top / top.peak)
    return _member_vp(v0, a0, _member_root(True, v0, a0, distance, low, max(fr.v, low),
                                           gap_low, gap_top, fr), fr)


def _member_root_python(on_vp: bool, v0: float, a0: float, distance: float, lo: float,
                        hi: float, f_lo: float, f_hi: float, fr: Frame) -> float:
    """Return the peak speed vp (``on_vp``) or a1 in [lo, hi] of the member moving ``distance``.

    :func:`_root` of the member's displacement - ``distance`` (f_lo, f_hi at lo, hi), along
    :func:`_member_vp` or :func:`_member_a1`. The reference of the compiled
    ``_quick_plan.four_jerk_root`` (test/plan/test_move_compiled.py), which this module's
    plan calls where the compiled plan_move declines (_quick_four_jerk.c has the whole plan:
    :func:`plan` is its reference, test/plan/test_four_jerk_compiled.py).
    """
    member = _member_vp if on_vp else _member_a1
    return _root(lambda x: displacement(v0, member(v0, a0, x, fr)) - distance, lo, hi, f_lo,
                 f_hi)


def motion_phases(member: Member, sign: float, then_more: bool = False) -> list:
    """Return ``member``'s non-empty phases as Motion takes them, in the frame of ``sign``.

    ``then_more``: a journey follows (a reversal): every phase is chained forward, so the
    turn at the stopping point is among the phases Motion.extent looks at.
    """
    phases: list[tuple[float, float, float, bool, float | None]] = [
        (t, sign * j, sign * a, True, None) for t, j, a in member.forward]
    if member.cruise > 0.0:
        phases.append((member.cruise, 0.0, 0.0, True, sign * member.peak))
    phases += [(t, sign * j, sign * a, then_more, None) for t, j, a in member.backward]
    phases = [phase for phase in phases if phase[0] > 0.0]
    if phases and not then_more:  # the last phase is anchored at rest at the end
        phases[-1] = phases[-1][:3] + (False, None)
    return phases


def _turn(v0, a0, fr):
    """Ease a braking that reverses (vn4 < 0) with +j4 until V = 0: (phase, p, a) there."""
    root = math.sqrt(max(a0 * a0 - 2.0 * fr.j4 * v0, 0.0))
    length = 2.0 * v0 / (root - a0)  # the first root of v0 + a0 t + j4 t^2/2, stable
    length = min(length, -a0 / fr.j4)
    moved, _ = _forward(v0, [(length, fr.j4, a0)])
    return (length, fr.j4, a0), moved, a0 + fr.j4 * length


def plan(p0: float, v0: float, a0: float, target: float | None, limits: LiftLimits,
         turned: bool = False) -> tuple[list, float]:
    """Plan from the moving state (p0, v0, a0) to rest at ``target`` (None: the stop).

    ``turned``: the state is where a reversing brake (vn4 < 0) was eased to V = 0; its
    acceleration, now in the new direction, may exceed a (up to b): accepted.

    :return: the phases (as Motion takes them) and the end position, m (``target``, or the
        stopping point)
    :raises ValueError: if the state cannot keep the limits (beyond rounding)
    """
    sign = travel_sign(v0, a0)
    v0, a0 = sign * v0, sign * a0
    fr = frame(v0, a0, limits, turned)
    if a0 < 0.0 and _ease_velocity(v0, a0, fr.j4) < 0.0:  # it must reverse: ease to V = 0
        (length, jerk, start), moved, a_turn = _turn(v0, a0, fr)
        try:
            phases, end = plan(p0 + sign * moved, 0.0, sign * a_turn, target, limits, True)
        except ValueError as error:
            raise ValueError(
                f'deceleration {-a0!r} m/s^2 at speed {v0!r} m/s reverses the car before '
                f'jerk_stop {fr.j4!r} m/s^3 can ease it, and then: {error}') from None
        if len(phases) > 1:  # from V = 0 exactly, chained forward: the turn is an extreme
            phases[0] = phases[0][:3] + (True, 0.0)
        return [(length, sign * jerk, sign * start, True, None)] + phases, end
    stop = stop_member(v0, a0, fr)
    stop_distance = displacement(v0, stop)
    end = p0 + sign * stop_distance
    if target is None:
        return motion_phases(stop, sign), end
    distance = sign * (target - p0)
    if abs(distance - stop_distance) <= TARGET_RTOL * max(abs(p0), abs(target),
                                                          abs(stop_distance)):
        return motion_phases(stop, sign), target
    if distance < stop_distance:  # behind: the stop, then the journey from rest there
        journey = plan_journey(target - end, limits)
        return motion_phases(stop, sign, True) + journey_phases(journey, limits), target
    return motion_phases(move_member(v0, a0, distance, stop_distance, fr), sign), target


def journey_phases(journey, limits: LiftLimits) -> list:
    """Return the phases of non-zero length of a FourJerkJourney, signed, as Motion takes them.

    The first starts from rest (its exact V is 0).
    """
    sign = -1.0 if journey.distance < 0.0 else 1.0
    j1, j2, j3, j4 = (sign * jerk for jerk in limits.jerks)
    up, down = sign * journey.peak_acceleration, sign * journey.peak_deceleration
    t1, t2, t3, t4, t5, t6, t7 = journey.phase_times
    phases = [(t1, j1, 0.0, True, 0.0), (t2, 0.0, up, True, None), (t3, -j2, up, True, None),
              (t4, 0.0, 0.0, True, sign * journey.peak_velocity), (t5, -j3, 0.0, False, None),
              (t6, 0.0, -down, False, None), (t7, j4, -down, False, None)]
    return [phase for phase in phases if phase[0] > 0.0]


try:  # the root compiled, which setup.py builds; without it, the same in Python
    from lift_kinematics.plan._quick_plan import bind_four_jerk_root as _bind_four_jerk_root
    from lift_kinematics.plan._quick_plan import four_jerk_root as _member_root
    # It calls the reference where it declines (other arguments, or where it would raise).
    _bind_four_jerk_root(_member_root_python)
except ImportError:  # a source tree used without a build
    _member_root = _member_root_python
