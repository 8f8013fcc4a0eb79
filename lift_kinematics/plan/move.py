"""Time-optimal, jerk-limited motion from any moving state to rest at a target.

A car at position p0 (m) with velocity v0 (m/s) and acceleration a0 (m/s^2) is brought to
rest, A = 0 and V = 0, at a target position under the limits |V| <= v, |A| <= a, |J| <= j,
in the least time (the profile ruckig finds for target velocity and acceleration 0).

The time-optimal profiles form one family per direction. For a target at or beyond the
stopping point (the end of the shortest stop), in the "up" frame, the jerk pattern is

    +j (a0 -> a1), 0 at a1 = a, -j (a1 -> -a2), 0 at -a2 = -a, +j (-a2 -> 0)

with a cruise at +v inserted where A crosses 0 when the peak velocity vp reaches v. Its
velocity must end at 0: with no constant-acceleration phases a1^2 - a2^2 = a0^2/2 - j*v0.
The family starts at the shortest stop (the first phase empty if
vn = v0 + a0*|a0|/(2j) >= 0, the velocity where a0 first reaches 0 when the jerk only brings
it to 0; the last three phases empty otherwise) and its displacement grows with a1, then
with the constant-acceleration and cruise phases. For a0 < 0 and vn >= 0, a1 starts below 0
(the car eases its braking, then stops: there is no interior velocity extremum). A target
behind the stopping point is the mirror image (the down frame): the car reverses through
zero velocity with the acceleration continuous.

A member of the family is the tuple (a1, h1, a2, h2): the two peak accelerations (m/s^2)
and the times held at them (s). Between the points where a limit starts to bind the
displacement is a polynomial (rational in u) in the variable chosen per piece (u = a1 + a2,
a1, a2 or vp), smooth where a square root would not be; the piece is found by bisection
over the points, the root in it by Newton steps with the exact derivative, kept inside the
bracket, to the last bits; where the displacement is a quadratic (a1 = a2 = a, in vp) they
start from its root, else from the secant point. No general-purpose optimiser is used.
The pieces of the model (the family's constants, members, stop, displacement, the pieces
between points and their members) are :mod:`lift_kinematics.plan.profile`'s, which also
holds their vectorised forms (:mod:`lift_kinematics.plan.arrival`'s); the solver is here.
Phases before the velocity extremum are evaluated forward from the start state, the later
ones (and the last one in any case) backward from the target, so a motion starts at its
state exactly and ends exactly at (target, 0, 0).

Two inputs are ill-conditioned at the root of their distance from a special value, and
rounding is taken as that value: vn within 1e-12 (relative) of 0 is 0, as the states in a
motion's last jerk phase have it; a target within 1e-12 of the stopping point is reached by
the shortest stop.

States within a relative 1e-12 of a limit (the states the library's own motions pass
through, up to rounding) are accepted and planned as if on the edge: the limits used are
widened to the state's own |v0|, |a0| and |vn| where these exceed them by rounding.
All quantities are SI (REP 103) and float64.
"""

import inspect
import itertools
import math
from typing import cast, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan import four_jerk_moves
from lift_kinematics.plan.journey import (
    _require_finite, CONDITION_FULL_SPEED, FourJerkJourney, Journey, LiftLimits, plan_journey,
    RestJourney, Sample)
from lift_kinematics.plan.profile import (
    at_a1, at_peak, displacement, family_constants, family_constants_array, Member, MEMBERS,
    piece, planning_limits, planning_limits_array, stop_profile, stop_profile_array,
    TARGET_RTOL, VP)


class MotionState(NamedTuple):
    """Kinematic state of the car at one instant (absolute position, signed, SI)."""

    position: float  # m
    velocity: float  # m/s
    acceleration: float  # m/s^2


# What a set-point carries (Motion.stream_values): J, A, V, position, distance from the start.
StreamValues = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _as_float(name, value):
    """Return ``value`` (a number or a 0-d array) as a float, or raise ValueError."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if type(value) is float and math.isfinite(value):
        return value
    return _require_finite(name, value)


def checked_state(state: MotionState,
                  limits: LiftLimits) -> tuple[MotionState, float, float, float, float, float]:
    """Validate ``state`` against ``limits``; return it as floats and the limits to plan with.

    :return: ``(state, p0, v0, a0, v, a)``: a MotionState of floats (``state`` itself if it
        is one), its fields, and the limits v (m/s), a (m/s^2), widened to the state's own
        speed and |a0| where rounding puts these beyond them
        (:func:`lift_kinematics.plan.profile.planning_limits`)
    :raises ValueError: if the state is not finite or the limits cannot be kept from it
    :raises TypeError: if ``state`` or ``limits`` has the wrong type
    """
    state, p0, v0, a0 = checked_fields(state, limits)
    if not limits.one_jerk:
        four_jerk_moves.frame(*four_jerk_moves.travel_state(v0, a0), limits)
        return state, p0, v0, a0, limits.max_velocity, limits.max_acceleration
    v, a = planning_limits(v0, a0, limits.max_velocity, limits.max_acceleration,
                           limits.max_jerk)
    return state, p0, v0, a0, v, a


def checked_fields(state: MotionState, limits: LiftLimits
                   ) -> tuple[MotionState, float, float, float]:
    """Check the types of ``state`` and ``limits``; return the state as floats and its fields.

    :raises ValueError: if a field is not finite
    :raises TypeError: if ``state`` or ``limits`` has the wrong type
    """
    if not isinstance(state, MotionState):
        raise TypeError(f'state must be a MotionState, got {type(state).__name__}')
    if type(limits) is not LiftLimits:
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    p0, v0, a0 = state
    # A finite sum of three floats has finite terms: one test for the common case.
    if not (type(p0) is float and type(v0) is float and type(a0) is float
            and math.isfinite(p0 + v0 + a0) and type(state) is MotionState):
        p0 = _as_float('position', p0)
        v0 = _as_float('velocity', v0)
        a0 = _as_float('acceleration', a0)
        state = MotionState(p0, v0, a0)
    return state, p0, v0, a0


def _solve_increasing(member, v0, a0, a, j, k, distance, lo, hi, f_lo, f_hi, quadratic):
    """Root x in [lo, hi] of f(x) = displacement of ``member(x)`` - ``distance``, to the last bits.

    f is increasing, f_lo = f(lo) < 0 <= f_hi = f(hi); ``member(x, a, j, k)`` returns the
    family member at x and its derivative with respect to x. ``quadratic`` > 0: f is a
    quadratic in x with this coefficient of x^2, and Newton starts from its root (through
    the two ends), else from the secant point; the steps are kept inside the bracket (which
    shrinks with every evaluation) by bisection.
    """
    if quadratic > 0.0:
        width = hi - lo
        slope = (f_hi - f_lo) / width - quadratic * width  # f'(lo), >= 0: no cancellation
        x = lo - 2.0 * f_lo / (slope + math.sqrt(slope * slope - 4.0 * quadratic * f_lo))
    else:
        x = lo - f_lo * (hi - lo) / (f_hi - f_lo)
    for _ in range(100):
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        (a1, h1, a2, h2), direction = member(x, a, j, k)
        value, slope = displacement(v0, a0, j, a1, h1, a2, h2, direction)
        value -= distance
        if value < 0.0:
            lo = x
        elif value > 0.0:
            hi = x
        else:
            return x
        step = value / slope if slope > 0.0 else math.inf
        if abs(step) <= 2.0 * math.ulp(x) or hi - lo <= 2.0 * math.ulp(max(abs(lo), abs(hi))):
            return min(max(x - step, lo), hi)
        x -= step
    return x


def solve_piece(kind: int, x_low: float, x_high: float, gap_low: float, gap_high: float,
                v0: float, a0: float, distance: float, a: float, j: float, k: float) -> Member:
    """Return the up-frame family member on one piece that moves ``distance`` m.

    The scalar solver of a piece, plan_move's own (and arrival_times' for the cases its
    vectorised Newton leaves). The reference of the compiled ``_quick_plan.solve_piece``
    (what ``solve_piece`` is when the extension is built; test/plan/test_move_compiled.py).

    :param kind: the piece, :data:`~lift_kinematics.plan.profile.U`, ``A1``, ``A2`` or ``VP``
        (:func:`~lift_kinematics.plan.profile.piece`)
    :param x_low, x_high: its ends in its own variable; ``gap_low`` < 0 <= ``gap_high``: the
        displacement there - ``distance`` (m)
    :param v0, a0: the state in the up frame; ``a``, ``j``: the limits to plan with; ``k``:
        :func:`~lift_kinematics.plan.profile.family_constants`' k of (v0, a0)
    """
    member = MEMBERS[kind]
    x = _solve_increasing(member, v0, a0, a, j, k, distance, x_low, x_high, gap_low, gap_high,
                          1.0 / a if kind == VP else 0.0)  # VP: the displacement grows as vp^2/a
    return member(x, a, j, k)[0]


def _plan_up(v0, a0, distance, v, a, j, vn, k):
    """Return the up-frame family member moving ``distance`` m (beyond the stopping point).

    ``vn``, ``k``: :func:`~lift_kinematics.plan.profile.family_constants` of (v0, a0).
    Returns the member and the time at vp = v (s).
    """
    a1_cruise = math.sqrt(max(k + j * v, 0.0))  # a1 reaching vp = v
    if vn >= 0.0:
        a1_low = a0
    elif k <= a * a:
        a1_low = math.sqrt(k)
    else:
        a1_low = None  # even the shortest stop holds a1 = a
    reaches_a = a1_low is None or a1_cruise > a  # a1 = a before vp reaches v
    if reaches_a:  # where a1 = a begins
        vp_low = 0.0 if a1_low is None else max((a * a - k) / j, 0.0)

    def point(kind, x):  # (kind, x, member, gap), gap = its displacement - distance
        member = at_a1(x, a, j, k) if kind == 'a1' else at_peak(x, a, j, k)
        return kind, x, member, displacement(v0, a0, j, *member) - distance

    # The displacement grows along the points (below) up to the last, where vp reaches v
    # (vp_low <= v and a1_low <= a1_cruise but for rounding): past it, cruise; else bisect.
    high = point('vp', max(vp_low, v)) if reaches_a else point('a1', max(a1_low, a1_cruise))
    if high[3] < 0.0:
        return high[2], -high[3] / v
    # Points along the family where a limit starts or stops binding, as (kind, x): kind
    # 'a1' (x = a1 < a) or 'vp' (a1 = a, x = peak velocity); the first is the stop.
    points = []
    if a1_low is not None:
        a1_high = min(a, a1_cruise)
        turns = [a1_low, a1_high] + ([0.0] if a1_low < 0.0 < a1_high else [])
        if a * a + k > 0.0:  # a2 reaches a where a1 = -+sqrt(a^2 + k)
            edge = math.sqrt(a * a + k)
            turns += [x for x in (-edge, edge) if a1_low < x < a1_high]
        points += [('a1', a1) for a1 in sorted(turns)]
    if reaches_a:
        turns = [vp_low, v]
        if vp_low < a * a / j < v:
            turns.append(a * a / j)
        points += [('vp', vp) for vp in sorted(turns)]
    low, bottom, top = None, 0, len(points) - 1
    while top - bottom > 1:
        middle = point(*points[(bottom + top) // 2])
        if middle[3] >= 0.0:
            high, top = middle, (bottom + top) // 2
        else:
            low, bottom = middle, (bottom + top) // 2
    if low is None:
        low = point(*points[bottom])
    if high[3] == 0.0 or low[3] >= 0.0 or low[0] != high[0]:
        return high[2] if low[3] < 0.0 else low[2], 0.0  # a point itself (two names of one)
    kind, x_low, x_high = piece(low[0] == 'vp', low[1], high[1], low[2], high[2], a, j, k)
    return _solve_piece_python(kind, x_low, x_high, low[3], high[3], v0, a0, distance, a, j,
                               k), 0.0


class Motion:
    """A planned motion from a state to rest: an immutable record. See :func:`plan_move`.

    :ivar state: the :class:`MotionState` it starts from (time 0)
    :ivar end_position: where it ends at rest, m (the target of :func:`plan_move`)
    :ivar limits: the :class:`LiftLimits` it keeps
    :ivar condition: from rest, the journey's condition ``'A'``, ``'B'`` or ``'C'``
        (:func:`lift_kinematics.plan_journey`); ``None`` for a motion from a moving state
    :ivar duration: s from the state's instant to rest
    :ivar switch_times: end time of each phase (s, read-only array; the last is the
        duration). Phases of zero length are left out, except from rest, where these are
        plan_journey's switch times t1..tn exactly.
    """

    __slots__ = ('_state', '_end_position', '_limits', '_condition', '_duration', '_phases',
                 '_journey', '_arrays', '_extent')
    _phases: list | bytes  # bytes: the compiled plan's packed form

    def __init__(self, state: MotionState, end_position: float, limits: LiftLimits,
                 condition: str | None, phases: list, journey: RestJourney | None = None) -> None:
        """Store a motion of ``phases``: (length s, jerk, A at start, forward, exact V or None).

        The phase end times are the running sum of the lengths, or ``journey``'s switch
        times; both are computed on first use (they cost more than planning). The compiled
        plan_move makes its Motions without this: ``_phases`` is then its packed form,
        unpacked on first use (:meth:`_phase_list`).
        """
        if journey is None:
            duration = 0.0
            for phase in phases:
                duration += phase[0]
        else:
            duration = journey.duration
        if not math.isfinite(duration):
            raise ValueError(f'motion to {end_position!r} m takes longer than float64 can hold')
        self._state, self._end_position, self._limits = state, end_position, limits
        self._condition, self._duration, self._phases = condition, duration, phases
        self._journey, self._arrays = journey, None
        self._extent: tuple[float, float] | None = None

    @property
    def state(self) -> MotionState:
        """The MotionState at time 0."""
        return self._state

    @property
    def end_position(self) -> float:
        """Where it ends at rest, m."""
        return self._end_position

    @property
    def limits(self) -> LiftLimits:
        """The LiftLimits it keeps."""
        return self._limits

    @property
    def condition(self) -> str | None:
        """'A', 'B', 'C' from rest, or None."""
        return self._condition

    @property
    def duration(self) -> float:
        """Time to rest, s."""
        return self._duration

    @property
    def journey(self) -> RestJourney | None:
        """From rest, the plan_journey journey it follows (a FourJerkJourney for four jerks)."""
        return self._journey

    def _phase_list(self) -> list:
        """Return the phases as Motion.__init__ takes them (the compiled plan's unpacked)."""
        phases = self._phases
        return phases if isinstance(phases, list) else _unpack_phases(phases)

    def __repr__(self) -> str:
        """Show where the motion goes and how long it takes."""
        return (f'Motion(state={self.state}, end_position={self.end_position!r}, '
                f'duration={self.duration!r})')

    def _tables(self):
        """Phase start, anchor time, J, A, V, D at the anchor, phase end: read-only arrays.

        Forward phases (before the velocity extremum) are anchored at their start and chained
        from the state; the others at their end, chained back from rest at the end position.
        Built on first use.
        """
        if self._arrays is None:
            phases = self._phase_list()
            boundaries = (list(itertools.accumulate(phase[0] for phase in phases))
                          if self._journey is None else self._journey.switch_times.tolist())
            tables = _chain(self.state, self.end_position, phases, boundaries)
            self._arrays = [np.array(column, dtype=np.float64) for column in tables]
            for table in self._arrays:
                table.flags.writeable = False
        return self._arrays

    @property
    def switch_times(self) -> np.ndarray:
        """Phase end times t1..tn in s (read-only); the last is the duration."""
        return self._tables()[6]

    def sample(self, time: ArrayLike) -> Sample:
        """Return J, A, V and D (absolute position) at ``time`` (s since the state's instant).

        ``time`` is a number or an array (the Sample has its shape). At t = 0 the values are
        the state's exactly, from t = duration on rest at ``end_position`` exactly; before
        t = 0 the state is held with J = 0 (a consumer streaming from a clock may ask for an
        instant just before the motion it switched to). J takes the next phase's value at a
        phase boundary.

        :raises ValueError: if a time is not finite
        """
        try:
            times = np.asarray(time, dtype=np.float64)
        except OverflowError:  # an int beyond float64
            raise ValueError('sample times must be finite') from None
        t = times.reshape(-1)
        if not np.all(np.isfinite(t)):
            raise ValueError('sample times must be finite')
        starts, anchors, jerks, accelerations, velocities, positions, _ = self._tables()
        values = np.empty((4, t.size))  # J, A, V, D
        if starts.size:
            phase = np.maximum(np.searchsorted(starts, t, side='right') - 1, 0)
            u = t - anchors.take(phase)  # s from the phase's anchor (its start or its end)
            jerk, ak, vk = jerks.take(phase), accelerations.take(phase), velocities.take(phase)
            values[0] = jerk
            values[1] = ak + jerk * u
            values[2] = vk + 0.5 * u * (ak + values[1])
            values[3] = positions.take(phase) + u * (vk + u * (2.0 * ak + values[1]) / 6.0)
        state = self.state
        before, after = t <= 0.0, t >= self.duration
        values[:, before] = np.array([[0.0], [state.acceleration], [state.velocity],
                                      [state.position]])
        if starts.size:
            values[0, before & (t == 0.0)] = jerks[0]
        values[:, after] = np.array([[0.0], [0.0], [0.0], [self.end_position]])
        return Sample(times, *(row.reshape(times.shape) for row in values))

    def stream_values(self, time: ArrayLike) -> StreamValues:
        """Return a set-point's (J, A, V, position, distance from the start) at ``time`` s."""
        s = self.sample(time)
        return s.jerk, s.acceleration, s.velocity, s.position, s.position - self.state.position

    @property
    def extent(self) -> tuple[float, float]:
        """The lowest and highest position the motion reaches, ``(low, high)`` in m (floats).

        Exact, not sampled: the extremes of a continuous position lie at its start, its end or
        an instant where the velocity is 0. Within each phase of constant jerk J the velocity
        is the quadratic V(u) = V_k + A_k u + J u^2/2 in the time u since the phase's start,
        so its zeros in the phase are closed-form roots, and the positions there give the
        extremes to rounding (the position is stationary at a zero of V, so an error in the
        root moves it to second order only).
        A motion from rest (Peters' journey) is monotone: ``(start, end)`` in order. Computed
        on first use, then kept.
        """
        if self._extent is None:
            start, end = self.state.position, self.end_position
            self._extent = ((min(start, end), max(start, end)) if self.condition is not None
                            else _extent(self.state, end, self._phase_list()))
        return self._extent

    def state_at(self, time: float) -> MotionState:
        """Return the :class:`MotionState` (floats) at ``time`` s, to re-plan from."""
        s = self.sample(float(time))
        return MotionState(float(s.position), float(s.velocity), float(s.acceleration))


def _extent(state, end, phases):
    """Return Motion.extent (m) of ``phases`` (Motion.__init__) from ``state`` to ``end``.

    Only the forward phases, before the velocity extremum, can hold an extremum of the
    position: after it the magnitude of V falls to 0 at rest with V of one sign, so the
    position runs on monotonically to ``end`` (in the up frame A <= 0 from the peak
    velocity, or throughout when a1 < 0, and V ends at 0). The forward phases are chained
    from the state as Motion._tables chains them. In a phase of length T, jerk J, A = a and
    V = v at its start, V(u) = v + a u + J u^2/2 has a zero in [0, T] only if V changes
    sign between the ends or at the vertex u = -a/J; only then are its roots solved for
    (stable form, clamped into the phase: every point evaluated is one the motion passes)
    and the positions there compared.
    """
    p, v = state.position, state.velocity
    low, high = min(p, end), max(p, end)
    for (length, jerk, a, forward, exact), following in zip(phases, phases[1:]):
        if not forward:
            break
        if exact is not None:
            v = exact
        v_end = v + 0.5 * length * (a + following[2])
        if v * v_end <= 0.0 or (jerk != 0.0 and 0.0 < -a * jerk < length * jerk * jerk
                                and v * (v - 0.5 * a * a / jerk) <= 0.0):
            if jerk == 0.0:
                roots = (-v / a,) if a != 0.0 else (0.0,)
            else:
                root = math.sqrt(max(a * a - 2.0 * jerk * v, 0.0))
                q = -0.5 * (a + math.copysign(root, a))
                roots = (q / (0.5 * jerk), v / q) if q != 0.0 else (0.0,)
            for u in roots:
                u = min(max(u, 0.0), length)
                x = p + u * (v + u * (0.5 * a + jerk * u / 6.0))
                low, high = min(low, x), max(high, x)
        p += 0.5 * length * (v + v_end) - jerk * length * length * length / 12.0
        v = v_end
    return low, high


def _chain(state, end_position, phases, boundaries):
    """Compute the tables of Motion._tables, as lists."""
    count = len(phases)
    accelerations = [phase[2] for phase in phases] + [0.0]
    velocities, positions = [0.0] * (count + 1), [0.0] * (count + 1)
    p, v = state.position, state.velocity
    forward = 0
    while forward < count and phases[forward][3]:  # forward: V, D at each phase start
        length, jerk, a_start, _, exact = phases[forward]
        if exact is not None:
            v = exact
        velocities[forward], positions[forward] = v, p
        a_end = accelerations[forward + 1]
        v_end = v + 0.5 * length * (a_start + a_end)
        p += 0.5 * length * (v + v_end) - jerk * length * length * length / 12.0
        v = v_end
        forward += 1
    p, v = end_position, 0.0
    for index in range(count - 1, forward - 1, -1):  # backward: V, D at each phase end
        length, jerk = phases[index][:2]
        velocities[index + 1], positions[index + 1] = v, p
        v_start = v - 0.5 * length * (accelerations[index] + accelerations[index + 1])
        p -= 0.5 * length * (v_start + v) - jerk * length * length * length / 12.0
        v = v_start
    starts = [0.0] + list(boundaries[:-1]) if count else []
    anchored = [i if i < forward else i + 1 for i in range(count)]
    return (starts, [starts[i] if i < forward else boundaries[i] for i in range(count)],
            [phase[1] for phase in phases], [accelerations[i] for i in anchored],
            [velocities[i] for i in anchored], [positions[i] for i in anchored], boundaries)


def _family_phases(member, cruise, a0, v, j, sign):
    """Return the non-empty phases of an up-frame family member, in the frame of ``sign``.

    ``cruise`` is the time at vp = v (s), ``sign`` +1 for the up frame, -1 for its mirror.
    """
    a1, h1, a2, h2 = member
    sj = sign * j
    if a1 >= 0.0:  # A crosses 0 during the deceleration: split there for the cruise
        phases = ((a1 - a0) / j, sj, sign * a0, True, None), (h1, 0.0, sign * a1, True, None), \
            (a1 / j, -sj, sign * a1, True, None), (cruise, 0.0, 0.0, True, sign * v), \
            (a2 / j, -sj, 0.0, False, None)
    else:  # easing the braking, then a stop: no velocity extremum before rest
        phases = ((a1 - a0) / j, sj, sign * a0, True, None), \
            ((a1 + a2) / j, -sj, sign * a1, False, None)
    phases += (h2, 0.0, -sign * a2, False, None), (a2 / j, sj, -sign * a2, False, None)
    phases = [phase for phase in phases if phase[0] > 0.0]
    if phases:  # the last phase is anchored at rest at the end in any case
        phases[-1] = phases[-1][:3] + (False, None)
    return phases


def _journey_motion(state, target, limits):
    """Plan from rest: plan_journey's motion, positions from the state's, ending at target."""
    if not limits.one_jerk:
        return _four_jerk_journey_motion(state, target, limits)
    journey = cast(Journey, plan_journey(target - state.position, limits))
    sign = -1.0 if journey.distance < 0.0 else 1.0
    t1, t2, t4 = journey.jerk_time, journey.constant_acceleration_time, journey.cruise_time
    sj, sa = sign * limits.max_jerk, sign * journey.peak_acceleration
    rise = [(t1, sj, 0.0, True, None)]
    if journey.condition != 'C':
        rise.append((t2, 0.0, sa, True, None))
    rise.append((t1, -sj, sa, True, None))
    if journey.condition == CONDITION_FULL_SPEED:
        rise.append((t4, 0.0, 0.0, True, sign * journey.peak_velocity))
    fall = [(t1, -sj, 0.0, False, None)]
    if journey.condition != 'C':
        fall.append((t2, 0.0, -sa, False, None))
    fall.append((t1, sj, -sa, False, None))
    return Motion(state, target, limits, journey.condition, rise + fall, journey)


def _four_jerk_journey_motion(state, target, limits):
    """Plan from rest with four jerks: the FourJerkJourney's phases, each with its own jerk.

    The phases of non-zero length of +j1, 0, -j2, cruise, -j3, 0, +j4 (signed for the
    direction), so they match the journey's switch times one for one.
    """
    journey = cast(FourJerkJourney, plan_journey(target - state.position, limits))
    return Motion(state, target, limits, journey.condition,
                  four_jerk_moves.journey_phases(journey, limits), journey)


def plan_move(state: MotionState, target: float, limits: LiftLimits) -> Motion:
    """Plan the time-optimal, jerk-limited motion from ``state`` to rest at ``target``.

    From rest it is Peters' journey (:func:`lift_kinematics.plan_journey`: same condition
    and switch times). A target behind the stopping point is reached by reversing through
    zero velocity; one within rounding of it is the shortest stop, ending at ``target``.

    :param state: a :class:`MotionState` (m, m/s, m/s^2)
    :param target: where to come to rest, m (absolute)
    :param limits: a :class:`LiftLimits`
    :raises ValueError: if a value is not finite, or the limits cannot be kept from ``state``
        (|v0| > v, |a0| > a, or v0 + a0*|a0|/(2j) beyond +-v), saying why
    :raises TypeError: if ``state`` or ``limits`` has the wrong type
    """
    if type(limits) is LiftLimits and limits._template is not None:
        return _four_jerk_move(state, target, limits)
    state, p0, v0, a0, v, a = checked_state(state, limits)
    if type(target) is not float or not math.isfinite(target):
        target = _as_float('target', target)
    j = limits.max_jerk
    distance = target - p0
    if not math.isfinite(distance):
        raise ValueError(f'target {target!r} m is too far from position {p0!r} m for float64')
    if v0 == 0.0 and a0 == 0.0:
        return _journey_motion(state, target, limits)
    return Motion(state, target, limits, None, _move_phases(p0, v0, a0, target, v, a, j))


def _move_phases_python(p0: float, v0: float, a0: float, target: float, v: float, a: float,
                        j: float) -> list:
    """Return plan_move's phases (Motion's) from the moving state (p0, v0, a0) to ``target``.

    ``v``, ``a``: the limits to plan with (:func:`checked_state`), ``j``: max_jerk. The
    reference of the compiled ``_quick_plan.move_phases``, which does the same float
    operations in the same order (test/plan/test_move_compiled.py).
    """
    distance = target - p0
    vn, k = family_constants(v0, a0, j)
    stop = stop_profile(a0, a, j, vn, k)
    stop_distance = displacement(v0, a0, j, *stop)
    if abs(distance - stop_distance) <= TARGET_RTOL * max(abs(p0), abs(target),
                                                          abs(stop_distance)):
        return _family_phases(stop, 0.0, a0, v, j, 1.0)
    sign = 1.0
    if distance < stop_distance:  # behind the stopping point: the mirror image, down frame
        sign, v0, a0, distance = -1.0, -v0, -a0, -distance
        vn, k = family_constants(v0, a0, j)
    member, cruise = _plan_up(v0, a0, distance, v, a, j, vn, k)
    return _family_phases(member, cruise, a0, v, j, sign)


def _stop_phases_python(v0: float, a0: float, v: float, a: float,
                        j: float) -> tuple[float, list]:
    """Return plan_stop's displacement (m) and phases from (v0, a0) (limits as plan_move's).

    The reference of the compiled ``_quick_plan.stop_phases`` (as :func:`_move_phases_python`).
    """
    stop = stop_profile(a0, a, j, *family_constants(v0, a0, j))
    return displacement(v0, a0, j, *stop), _family_phases(stop, 0.0, a0, v, j, 1.0)


def _four_jerk_move(state, target, limits):
    """plan_move (``target`` a number) or plan_stop (None) with four-jerk ``limits``."""
    state, p0, v0, a0 = checked_fields(state, limits)
    if target is not None:
        if type(target) is not float or not math.isfinite(target):
            target = _as_float('target', target)
        if not math.isfinite(target - p0):
            raise ValueError(f'target {target!r} m is too far from position {p0!r} m for '
                             'float64')
        if v0 == 0.0 and a0 == 0.0:
            return _journey_motion(state, target, limits)
    phases, end = four_jerk_moves.plan(p0, v0, a0, target, limits)
    return Motion(state, end, limits, None, phases)


def plan_stop(state: MotionState, limits: LiftLimits) -> Motion:
    """Plan the shortest jerk-limited stop from ``state`` (a :class:`Motion` to rest).

    The acceleration is taken to the deceleration's peak and back to 0 exactly as the
    velocity reaches 0 (ruckig's velocity control to velocity 0): the velocity never changes
    sign. It ends at :func:`stopping_position`.

    :raises ValueError: as :func:`plan_move`
    """
    if type(limits) is LiftLimits and limits._template is not None:
        return _four_jerk_move(state, None, limits)
    state, p0, v0, a0, v, a = checked_state(state, limits)
    moved, phases = _stop_phases(v0, a0, v, a, limits.max_jerk)
    return Motion(state, p0 + moved, limits, None, phases)


def stopping_position(state: MotionState, limits: LiftLimits) -> float | np.ndarray:
    """Where the shortest stop from ``state`` ends, m; vectorised over arrays of states.

    :param state: a :class:`MotionState` whose fields are numbers or arrays that broadcast
    :return: a float for a scalar state, else a float64 array of the broadcast shape
    :raises ValueError: if any state is not finite or the limits cannot be kept from it
        (the message names the first such state's index)
    """
    if not isinstance(state, MotionState):
        raise TypeError(f'state must be a MotionState, got {type(state).__name__}')
    if np.ndim(state.position) == np.ndim(state.velocity) == np.ndim(state.acceleration) == 0:
        if type(limits) is LiftLimits and limits._template is not None:
            return _four_jerk_move(state, None, limits).end_position
        _, p0, v0, a0, v, a = checked_state(state, limits)
        j = limits.max_jerk
        stop = stop_profile(a0, a, j, *family_constants(v0, a0, j))
        return p0 + displacement(v0, a0, j, *stop)
    return _stopping_positions(state, limits)


def _stopping_positions(state: MotionState, limits: LiftLimits) -> np.ndarray:
    """Return stopping_position of a state of arrays (float64, their broadcast shape)."""
    if type(limits) is not LiftLimits:
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    try:
        p0, v0, a0 = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in state))
    except (TypeError, ValueError) as error:
        raise ValueError(f'state fields must be numbers or arrays that broadcast: {error}') \
            from None
    if not limits.one_jerk:  # the scalar plan of each state (the same floats)
        ends = np.empty(p0.shape)
        for index in np.ndindex(p0.shape):
            try:
                ends[index] = _four_jerk_move(
                    MotionState(*(float(x[index]) for x in (p0, v0, a0))), None,
                    limits).end_position
            except ValueError as error:
                raise ValueError(f'state {index}: {error}') from None
        return ends
    j = limits.max_jerk
    # a within rounding of the edge: plan as on it.
    refused, _, a = planning_limits_array(v0, a0, limits.max_velocity,
                                          limits.max_acceleration, j)
    bad = refused | ~(np.isfinite(p0) & np.isfinite(v0) & np.isfinite(a0))
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        checked_state(MotionState(*(float(x[index]) for x in (p0, v0, a0))), limits)
    return p0 + displacement(v0, a0, j, *stop_profile_array(
        a0, a, j, *family_constants_array(v0, a0, j)))


_solve_piece_python, _plan_move_python, _plan_stop_python = solve_piece, plan_move, plan_stop
_new_state_python = MotionState.__new__
try:  # the scalar core compiled, which setup.py builds; without it, the same in Python
    from lift_kinematics.plan._quick_plan import bind_move as _bind_move
    from lift_kinematics.plan._quick_plan import bind_plan_move as _bind_plan_move
    from lift_kinematics.plan._quick_plan import move_phases as _move_phases
    from lift_kinematics.plan._quick_plan import new_state as _new_state
    from lift_kinematics.plan._quick_plan import plan_move as _compiled_plan_move
    from lift_kinematics.plan._quick_plan import plan_stop as _compiled_plan_stop
    from lift_kinematics.plan._quick_plan import solve_piece as _compiled_solve_piece
    from lift_kinematics.plan._quick_plan import stop_phases as _stop_phases
    from lift_kinematics.plan._quick_plan import unpack_phases as _unpack_phases
    # Each compiled function calls its reference where it declines (arguments that are not
    # floats, or where the Python would raise): the same results and errors. plan_move and
    # plan_stop compiled: a state of floats at one jerk or four without a Python frame, else
    # the Python functions above (kept as _plan_move_python and _plan_stop_python; their
    # docstrings are the documentation, their errors plan_move's and plan_stop's).
    _bind_move(_solve_piece_python, _move_phases_python, _stop_phases_python)
    _bind_plan_move(MotionState, Motion, LiftLimits, _plan_move_python, _plan_stop_python,
                    _new_state_python)
    # MotionState made in one allocation (else the namedtuple's __new__); help() and
    # inspect still show its fields.
    MotionState.__signature__ = inspect.signature(MotionState)  # type: ignore[attr-defined]
    MotionState.__new__ = _new_state  # type: ignore[method-assign, assignment]
    solve_piece = _compiled_solve_piece
    plan_move, plan_stop = _compiled_plan_move, _compiled_plan_stop
except ImportError:  # a source tree used without a build
    _move_phases, _stop_phases = _move_phases_python, _stop_phases_python
