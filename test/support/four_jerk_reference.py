"""An independent numeric reference of the four-jerk template, vectorised over cases.

Nothing here uses the library's thresholds, cases or closed forms. Each case is a limit set
(v, a, b, j1..j4) and a distance d, one array element each. Given a peak speed vp the template's
phases follow from what each jerk phase does (a ramp pair reaching acceleration ap gains
ap^2/(2 ja) + ap^2/(2 jb), ap capped at the limit, the rest of vp gained at the cap); the
distance is the state at the end of the seven phases integrated from rest, phase by phase,
from the jerks alone. The peak speed of d is found by bisection on vp over the float64 bit
patterns of [0, v] (ordered as the floats are), 64 halvings: the largest vp whose integrated
distance does not exceed d. A distance beyond the full-speed one cruises for the rest at v.

Cases are drawn by :func:`random_cases`: limit sets spread over slow and fast lifts, equal
and unequal jerks, and distances over five decades and at the thresholds of each set (which
the caller gives, as the library computes them: only where to look, not what to expect).
"""

from typing import NamedTuple

from lift_kinematics import journey_time, LiftLimits, plan_journey
import numpy as np


def speed_change(vp, rise, fall, limit):
    """Return rise, constant and fall lengths (s) and peak |A| (m/s^2) of a change to ``vp``."""
    gain_per_peak2 = 0.5 / rise + 0.5 / fall  # V gained in the ramps per ap^2
    peak = np.minimum(limit, np.sqrt(vp / gain_per_peak2))
    constant = np.maximum(vp - gain_per_peak2 * peak * peak, 0.0) / peak
    with np.errstate(invalid='ignore'):
        constant = np.where(peak > 0.0, constant, 0.0)
    return peak / rise, constant, peak / fall, peak


def phases(vp, limits, cruise=0.0):
    """T1..T7 (s, a (7, n) array) and the seven jerks (m/s^3) of the template reaching vp."""
    v, a, b, j1, j2, j3, j4 = limits
    t1, t2, t3, _ = speed_change(vp, j1, j2, a)
    t7, t6, t5, _ = speed_change(vp, j4, j3, b)
    zero = np.zeros_like(vp)
    times = np.array([t1, t2, t3, zero + cruise, t5, t6, t7])
    jerks = np.array([j1, zero, -j2, zero, -j3, zero, j4])
    return times, jerks


def integrate(times, jerks):
    """States (J, A, V, D; (4, 8, n)) at the start of each phase and at the end, from rest."""
    n = times.shape[1]
    a = np.zeros(n)
    v = np.zeros(n)
    x = np.zeros(n)
    states = [np.array([jerks[0], a, v, x])]
    for k in range(7):
        t, j = times[k], jerks[k]
        x = x + (v + (0.5 * a + j * t / 6.0) * t) * t
        v = v + (a + 0.5 * j * t) * t
        a = a + j * t
        states.append(np.array([jerks[k + 1] if k < 6 else np.zeros(n), a, v, x]))
    return np.array(states).transpose(1, 0, 2)


def distance_at(vp, limits):
    """Return the integrated distance (m) of the template without cruise reaching ``vp``.

    :func:`integrate`'s arithmetic for the position only (what the bisection needs).
    """
    times, jerks = phases(vp, limits)
    a = v = x = 0.0
    for t, j in zip(times, jerks):
        x = x + (v + (0.5 * a + j * t / 6.0) * t) * t
        v = v + (a + 0.5 * j * t) * t
        a = a + j * t
    return x


def peak_speed(d, limits):
    """Return each distance's peak speed (m/s): bisection on the float bit patterns of [0, v]."""
    v = limits[0]
    lo = np.zeros(d.shape, dtype=np.int64)
    hi = v.view(np.int64).copy()
    for _ in range(64):
        mid = lo + (hi - lo + 1) // 2
        ok = distance_at(mid.view(np.float64), limits) <= d
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid - 1)
    return lo.view(np.float64)


def reference(d, limits):
    """Phase lengths T1..T7 (s; (7, n)), jerks and states at the phase starts of each case."""
    v = limits[0]
    full = distance_at(v, limits)
    cruising = d >= full
    vp = v.copy()
    short = ~cruising
    vp[short] = peak_speed(d[short], tuple(x[short] for x in limits))
    cruise = np.where(cruising, (d - full) / v, 0.0)
    times, jerks = phases(vp, limits, cruise)
    return times, jerks, integrate(times, jerks), vp


def evaluate(t, times, states):
    """J, A, V, D (4, n) of each case at its time ``t`` (s), from the phase-start states."""
    starts = np.concatenate([np.zeros((1, t.size)), np.cumsum(times, axis=0)])
    phase = np.clip((t[None, :] >= starts[1:]).sum(axis=0), 0, 7)
    columns = np.arange(t.size)
    u = np.clip(t - starts[phase, columns], 0.0, None)
    j, a, v, x = (states[i, phase, columns] for i in range(4))
    j = np.where(phase < 7, j, 0.0)
    return np.array([j, a + j * u, v + (a + 0.5 * j * u) * u,
                     x + (v + (0.5 * a + j * u / 6.0) * u) * u])


def random_limit_sets(rng, count):
    """(v, a, b, j1, j2, j3, j4) rows, log-uniform; one set in eight with equal jerks."""
    v = 10.0 ** rng.uniform(-0.7, 1.1, count)
    a = 10.0 ** rng.uniform(-0.7, 0.4, count)
    b = np.where(rng.random(count) < 0.2, a, 10.0 ** rng.uniform(-0.7, 0.4, count))
    jerks = 10.0 ** rng.uniform(-1.0, 0.7, (4, count))
    equal = rng.random(count) < 0.125
    jerks[:, equal] = jerks[0, equal]
    return np.array([v, a, b, *jerks]).T


def four_jerk_limits(row):
    """Return the LiftLimits of a row (v, a, b, j1..j4): four jerks and b set, j the largest."""
    v, a, b, j1, j2, j3, j4 = (float(x) for x in row)
    return LiftLimits(v, a, max(j1, j2, j3, j4), jerk_start=j1, jerk_end_accel=j2,
                      jerk_start_decel=j3, jerk_stop=j4, max_deceleration=b)


def thresholds(limits):
    """Return the library's thresholds of ``limits`` (m, ascending): where the cases change."""
    if limits.one_jerk:
        return [limits.full_acceleration_distance, limits.full_speed_distance]
    template = limits._template
    return [template.both_ramps_below, template.both_flat_from, template.full_speed_distance]


def library_phases(journey):
    """T1..T7 (s) of a journey of either kind (a one-jerk Journey's are symmetric)."""
    if journey.limits.one_jerk:
        t1, t2, t4 = (journey.jerk_time, journey.constant_acceleration_time,
                      journey.cruise_time)
        return (t1, t2, t1, t4, t1, t2, t1)
    return journey.phase_times


class Cases(NamedTuple):
    """The cases of one verification run, the library's answers and the reference's."""

    rows: np.ndarray  # (n, 7): v, a, b, j1..j4 of each case
    one_jerk: np.ndarray  # True where the limits are one jerk (a Journey)
    distance: np.ndarray  # d, m (signed)
    at_threshold: np.ndarray  # True for a threshold or a float step beside one
    duration: np.ndarray  # the library's T, s
    journey_time: np.ndarray  # journey_time of the case, s
    phases: np.ndarray  # (7, n) the library's T1..T7, s
    peaks: np.ndarray  # (3, n) peak acceleration, deceleration and speed
    sampled: np.ndarray  # indices of the cases sampled
    sample_times: np.ndarray  # (k, m) for the m sampled cases, s
    samples: np.ndarray  # (4, k, m) the library's J, A, V, D at them
    end_state: np.ndarray  # (3, m) D - d, V, A at t = T (all exactly 0)


def library_cases(seed, limit_sets, random_distances, samples_per_journey, sample_every=1):
    """Plan each case with the library: thresholds and a float step either side, and random.

    Per limit set: each threshold, its two float neighbours, and ``random_distances``
    log-uniform from 1e-4 to 10 times the full-speed distance, half of them downward. Every
    ``sample_every``-th case is sampled at ``samples_per_journey`` random times and at its end.
    """
    rng = np.random.default_rng(seed)
    rows = random_limit_sets(rng, limit_sets)
    out = {name: [] for name in Cases._fields}
    for row in rows:
        limits = four_jerk_limits(row)
        edges = []
        for value in thresholds(limits):
            edges += [np.nextafter(value, -np.inf), value, np.nextafter(value, np.inf)]
        full = limits.full_speed_distance
        randoms = full * 10.0 ** rng.uniform(-4.0, 1.0, random_distances)
        distances = np.concatenate([edges, randoms])
        distances *= np.where(rng.random(distances.size) < 0.5, -1.0, 1.0)
        out['journey_time'].append(journey_time(distances, limits))
        out['at_threshold'].append(np.arange(distances.size) < len(edges))
        for d in distances.tolist():
            journey = plan_journey(d, limits)
            duration = journey.duration
            if len(out['rows']) % sample_every == 0:
                times = np.append(duration * rng.random(samples_per_journey), duration)
                s = journey.sample(times)
                out['sampled'].append(len(out['rows']))
                out['sample_times'].append(times[:-1])
                out['samples'].append(np.array(s[1:])[:, :-1])
                out['end_state'].append((s.position[-1] - d, s.velocity[-1],
                                         s.acceleration[-1]))
            out['rows'].append(row)
            out['one_jerk'].append(limits.one_jerk)
            out['distance'].append(d)
            out['duration'].append(duration)
            out['phases'].append(library_phases(journey))
            out['peaks'].append((journey.peak_acceleration,
                                 getattr(journey, 'peak_deceleration',
                                         journey.peak_acceleration), journey.peak_velocity))
    return Cases(np.array(out['rows']), np.array(out['one_jerk']), np.array(out['distance']),
                 np.concatenate(out['at_threshold']), np.array(out['duration']),
                 np.concatenate(out['journey_time']), np.array(out['phases']).T,
                 np.array(out['peaks']).T, np.array(out['sampled']),
                 np.array(out['sample_times']).T,
                 np.array(out['samples']).transpose(1, 2, 0), np.array(out['end_state']).T)


class Errors(NamedTuple):
    """The largest differences of the library from the reference over a run's cases."""

    cases: int
    duration: float  # relative
    journey_time: float  # relative, journey_time against the reference
    phases: float  # largest |T_k - T_k(ref)| / T(ref)
    jerk_mismatches: int  # samples away from the switch times with another jerk
    acceleration: float  # m/s^2, absolute
    velocity: float  # m/s
    position: float  # m
    peak_excess: float  # four-jerk: largest peak |A| / a, |A| / b, |V| / v beyond 1 (<= 0)
    one_jerk_peak_excess: float  # the same for one jerk (c8ce3c7's: a float step at B/C)
    sample_excess: float  # the same over the samples (rounding: a few float steps)
    end_state: float  # largest |D(T) - d|, |V(T)|, |A(T)| (0: exact)


def compare(cases):
    """Errors of ``cases`` (library_cases) against the reference, every case at once."""
    d = np.abs(cases.distance)
    limits = tuple(cases.rows.T)
    times, jerks, states, vp = reference(d, limits)
    t_ref = times.sum(axis=0)
    ratios = np.max(cases.peaks / cases.rows[:, [1, 2, 0]].T, axis=0) - 1.0
    peak_excess = float(np.max(ratios[~cases.one_jerk], initial=-1.0))
    one_jerk_peak_excess = float(np.max(ratios[cases.one_jerk], initial=-1.0))
    # The sampled cases, each sample time a column of its own.
    k = cases.sample_times.shape[0]
    index = np.repeat(cases.sampled[None, :], k, axis=0).ravel()
    t = cases.sample_times.ravel()
    expected = evaluate(t, times[:, index], states[:, :, index])
    sign = np.sign(cases.distance[index])
    expected *= sign
    got = cases.samples.reshape(4, -1)
    near = np.min(np.abs(t - np.cumsum(times[:, index], axis=0)), axis=0) < 1e-9
    v, a, b = (cases.rows[index, i] for i in range(3))
    upward_a = got[1] * sign
    sample_excess = max(float(np.max(np.abs(got[2]) / v)), float(np.max(upward_a / a)),
                        float(np.max(-upward_a / b))) - 1.0
    return Errors(int(d.size), float(np.max(np.abs(cases.duration - t_ref) / t_ref)),
                  float(np.max(np.abs(cases.journey_time - t_ref) / t_ref)),
                  float(np.max(np.abs(cases.phases - times) / t_ref)),
                  int(np.count_nonzero((got[0] != expected[0]) & ~near)),
                  float(np.max(np.abs(got[1] - expected[1]))),
                  float(np.max(np.abs(got[2] - expected[2]))),
                  float(np.max(np.abs(got[3] - expected[3]))),
                  peak_excess, one_jerk_peak_excess, sample_excess,
                  float(np.max(np.abs(cases.end_state))))
