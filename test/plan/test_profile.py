"""Tests of the family's pieces (lift_kinematics.plan.profile): both forms, and the model.

Each vectorised piece must give its scalar twin's floats bit for bit, element by element,
over states and members drawn across both regimes (a^2 <= v*j and the slow lift); and the
pieces must describe the jerk pattern they claim, checked against an independent forward
integration of that pattern and against finite differences.
"""

import math

import numpy as np
import pytest

from lift_kinematics import LiftLimits
from lift_kinematics.plan import profile

SEEDS = range(6)


def draw(seed, count=400):
    """Return limits (v, a, j) and states (v0, a0) from which they can be kept, as arrays.

    Even seeds draw a^2 <= v*j, odd ones slow lifts; a tenth of the states sit on an edge.
    """
    rng = np.random.default_rng(seed)
    v, a = rng.uniform(0.5, 5.0), rng.uniform(0.3, 2.0)
    j = a * a / v * (rng.uniform(1.0, 4.0) if seed % 2 == 0 else rng.uniform(0.2, 0.9))
    v0, a0 = rng.uniform(-v, v, 4 * count), rng.uniform(-a, a, 4 * count)
    edge = rng.random(4 * count) < 0.1
    a0[edge] = rng.choice([-a, a, 0.0], np.count_nonzero(edge))
    v0[edge] = rng.choice([-v, v], np.count_nonzero(edge)) - a0[edge] * np.abs(a0[edge]) / (2 * j)
    keep = np.flatnonzero((np.abs(v0 + a0 * np.abs(a0) / (2 * j)) <= v) & (np.abs(v0) <= v))
    keep = keep[:count]
    return (v, a, j), v0[keep], a0[keep]


def assert_same_bits(vector, scalars):
    """Assert that the rows of ``vector`` are the scalar results, float for float."""
    expected = np.array(scalars, dtype=np.float64).T
    found = np.array([np.broadcast_to(np.asarray(row, dtype=np.float64), expected.shape[1:])
                      for row in vector])
    np.testing.assert_array_equal(found.view(np.int64), expected.view(np.int64))


def forward(v0, a0, j, member):
    """Return the end velocity and displacement of the member's jerk pattern (m/s, m).

    Chained forward from (0, v0, a0) phase by phase with the closed forms of constant jerk
    (an independent form: the module evaluates the later phases backward from rest).
    """
    a1, h1, a2, h2 = member
    p, v, acc = 0.0, v0, a0
    for jerk, length in ((j, (a1 - a0) / j), (0.0, h1), (-j, (a1 + a2) / j), (0.0, h2),
                         (j, a2 / j)):
        p += length * (v + length * (0.5 * acc + jerk * length / 6.0))
        v += length * (acc + 0.5 * jerk * length)
        acc += jerk * length
    return v, p


@pytest.mark.parametrize('seed', SEEDS)
def test_planning_limits_both_forms(seed):
    """The array form refuses where the scalar raises, and widens the limits as it does."""
    (v, a, j), v0, a0 = draw(seed)
    rng = np.random.default_rng(seed)
    v0 = np.concatenate((v0, rng.uniform(-1.5 * v, 1.5 * v, 200)))
    a0 = np.concatenate((a0, rng.uniform(-1.5 * a, 1.5 * a, 200)))
    refused, v_kept, a_kept = profile.planning_limits_array(v0, a0, v, a, j)
    for i, (x, y) in enumerate(zip(v0.tolist(), a0.tolist())):
        try:
            kept = profile.planning_limits(x, y, v, a, j)
        except ValueError:
            assert refused[i]
        else:
            assert not refused[i] and kept == (v_kept[i], a_kept[i])
    assert 0 < np.count_nonzero(refused) < refused.size


@pytest.mark.parametrize('seed', SEEDS)
def test_family_constants_and_stop_both_forms(seed):
    """family_constants and stop_profile: the array forms give the scalar floats."""
    (v, a, j), v0, a0 = draw(seed)
    vn, k = profile.family_constants_array(v0, a0, j)
    scalars = [profile.family_constants(x, y, j) for x, y in zip(v0.tolist(), a0.tolist())]
    assert_same_bits((vn, k), scalars)
    stops = [profile.stop_profile(y, a, j, *c) for y, c in zip(a0.tolist(), scalars)]
    assert_same_bits(profile.stop_profile_array(a0, a, j, vn, k), stops)


@pytest.mark.parametrize('seed', SEEDS)
def test_members_both_forms(seed):
    """deceleration, at_a1, at_peak and the four pieces' members: the scalar floats."""
    (v, a, j), v0, a0 = draw(seed)
    rng = np.random.default_rng(seed)
    _, k = profile.family_constants_array(v0, a0, j)
    vp = rng.uniform(0.0, 2.0 * v, k.size)
    a1 = np.where(k > 0.0, np.sqrt(np.abs(k)), 0.0) + rng.uniform(0.0, a, k.size)
    assert_same_bits(profile.deceleration_array(vp, a, j),
                     [profile.deceleration(x, a, j) for x in vp.tolist()])
    for array_form, scalar_form, x in ((profile.at_a1_array, profile.at_a1, a1),
                                       (profile.at_peak_array, profile.at_peak, vp)):
        assert_same_bits(array_form(x, a, j, k),
                         [scalar_form(y, a, j, c) for y, c in zip(x.tolist(), k.tolist())])
    for kind, x in ((profile.U, a1 + 0.1), (profile.A1, a1), (profile.A2, a1),
                    (profile.VP, vp)):
        kinds = np.full(x.size, kind)
        array_form = profile.member_vp_array if kind == profile.VP else profile.member_array
        member, rate = array_form(kinds, x, a, j, k)
        scalars = [profile.MEMBERS[kind](y, a, j, c) for y, c in zip(x.tolist(), k.tolist())]
        assert_same_bits(member, [m for m, _ in scalars])
        rows = [i for i in range(4) if rate[i] is not None]  # VP: the holds' rates only
        assert_same_bits([rate[i] for i in rows], [[r[i] for i in rows] for _, r in scalars])


@pytest.mark.parametrize('seed', SEEDS)
def test_pieces_both_forms(seed):
    """The scalar and array piece choose the same piece and ends for pairs of points."""
    (v, a, j), v0, a0 = draw(seed)
    rng = np.random.default_rng(seed)
    _, k = profile.family_constants_array(v0, a0, j)
    on_peak = rng.random(k.size) < 0.5
    scale = max(v, a * a / j)  # m/s: vp where a2 reaches a lies below it
    x_low = np.where(on_peak, rng.uniform(0.0, 2.0 * scale, k.size), rng.uniform(-a, a, k.size))
    x_high = x_low + np.where(on_peak, rng.uniform(0.0, scale, k.size),
                              rng.uniform(0.0, a, k.size))
    low, high = (np.array(np.broadcast_arrays(*profile.at_a1_array(x, a, j, k)))
                 for x in (x_low, x_high))
    found = profile.piece_array(on_peak, x_low, x_high, low, high, a, j, k)
    scalars = [profile.piece(bool(on_peak[i]), x_low[i], x_high[i], tuple(low[:, i]),
                             tuple(high[:, i]), a, j, k[i]) for i in range(k.size)]
    assert_same_bits(found, scalars)
    assert set(found[0].tolist()) == {profile.U, profile.A1, profile.A2, profile.VP}


@pytest.mark.parametrize('seed', SEEDS)
def test_members_end_at_rest_and_move_their_displacement(seed):
    """Every member of the family ends at rest, and moves what displacement says.

    The stop of each state, and members along a1 and along vp; checked by forward()
    (velocity to 1e-12 of the scale, displacement to 1e-10 relative).
    """
    (v, a, j), v0, a0 = draw(seed, count=100)
    for x, y in zip(v0.tolist(), a0.tolist()):
        vn, k = profile.family_constants(x, y, j)
        members = [profile.stop_profile(y, a, j, vn, k)]
        if vn >= 0.0:  # a1 from a0 up to a, then vp along a1 = a
            lowest = max(y, math.sqrt(max(k, 0.0)))
            members += [profile.at_a1(lowest + s * (a - lowest), a, j, k) for s in (0.3, 0.9)]
            members += [profile.at_peak(s * v, a, j, k) for s in (0.5, 1.0)
                        if s * v >= (a * a - k) / j]
        for member in members:
            v_end, moved = forward(x, y, j, member)
            scale = abs(x) + a * a / j
            assert abs(v_end) <= 1e-12 * scale, (x, y, member)
            assert profile.displacement(x, y, j, *member) == pytest.approx(
                moved, rel=1e-10, abs=1e-12 * scale * scale / a)


@pytest.mark.parametrize('seed', SEEDS)
def test_member_derivatives_match_finite_differences(seed):
    """The derivative of the displacement along each piece's member, against differences."""
    (v, a, j), v0, a0 = draw(seed)
    checked = set()
    for x, y in zip(v0.tolist(), a0.tolist()):
        vn, k = profile.family_constants(x, y, j)
        if vn < 0.0:
            continue
        low = max(y, math.sqrt(max(k, 0.0)))
        # Inside each piece, away from where a clamp at 0 would bend the member.
        points = [(profile.A1, low + 0.5 * (a - low)), (profile.VP, 2.5 * max(v, a * a / j))]
        if k > 0.0:
            points.append((profile.U, low + 0.5 * (a - low) + math.sqrt(k)))
        if 0.0 < k < a * a:  # a2 from where a1 reaches a, below a
            start = math.sqrt(a * a - k)
            points.append((profile.A2, start + 0.5 * (a - start)))
        for kind, at in points:
            member = profile.MEMBERS[kind]
            _, slope = profile.displacement(x, y, j, *member(at, a, j, k)[0],
                                            member(at, a, j, k)[1])
            step = 1e-6 * abs(at)
            ahead, behind = (profile.displacement(x, y, j, *member(at + s, a, j, k)[0])
                             for s in (step, -step))
            assert slope == pytest.approx((ahead - behind) / (2 * step), rel=1e-5, abs=1e-9), \
                (kind, x, y, at)
            checked.add(kind)
    assert checked == {profile.U, profile.A1, profile.A2, profile.VP}


def test_limits_from_the_library_plan_as_the_pieces_say():
    """A LiftLimits' own fields go into the pieces as floats (the form plan_move uses)."""
    limits = LiftLimits(2.5, 1.0, 2.0)
    v, a = profile.planning_limits(0.5, -0.25, limits.max_velocity, limits.max_acceleration,
                                   limits.max_jerk)
    assert (v, a) == (2.5, 1.0)
    with pytest.raises(ValueError, match='carries the speed to'):
        profile.planning_limits(2.4, 1.0, 2.5, 1.0, 2.0)
