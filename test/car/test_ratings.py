"""The car's ratings bind every request (lift_kinematics.car.ratings; no ROS)."""

import math
import re

from lift_kinematics import LiftLimits
from lift_kinematics.car.ratings import (FOUR_JERK_NAMES, LIMIT_NAMES, rated_limits, rating_of,
                                         resolve_limits)
import numpy as np
import pytest

RATINGS = LiftLimits(2.5, 1.0, 2.0)


def test_zero_means_the_rating():
    """A request of all zeros gets the ratings, field by field."""
    assert resolve_limits(RATINGS) == RATINGS
    assert resolve_limits(RATINGS, 0.0, 0.0, 0.0) == RATINGS
    assert resolve_limits(RATINGS, max_acceleration=0.5) == LiftLimits(2.5, 0.5, 2.0)
    assert resolve_limits(RATINGS, max_velocity=-0.0) == RATINGS


@pytest.mark.parametrize('name', LIMIT_NAMES)
def test_at_or_below_the_rating_is_granted(name):
    """Exactly the rating, one float step below it, or far below: granted as asked."""
    rating = getattr(RATINGS, name)
    for value in (rating, np.nextafter(rating, 0.0), rating * 1e-6):
        assert getattr(resolve_limits(RATINGS, **{name: value}), name) == value


@pytest.mark.parametrize('name', LIMIT_NAMES)
def test_above_the_rating_is_refused_naming_it(name):
    """One float step above the rating, or far above: ValueError naming field, value, rating."""
    rating = getattr(RATINGS, name)
    for value in (float(np.nextafter(rating, math.inf)), rating * 40.0, 1e300):
        with pytest.raises(ValueError) as refused:
            resolve_limits(RATINGS, **{name: value})
        message = str(refused.value)
        for word in (name, repr(value), 'rating', repr(rating)):
            assert word in message, message


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, -1.0, -5e-324, '3', None])
@pytest.mark.parametrize('name', LIMIT_NAMES)
def test_not_a_positive_number_is_refused_naming_it(name, value):
    """NaN, infinities, negatives and non-numbers: ValueError naming the field."""
    with pytest.raises(ValueError, match=name):
        resolve_limits(RATINGS, **{name: value})


def test_each_field_is_checked_against_its_own_rating():
    """A value fine for one field is refused for another whose rating is lower."""
    assert resolve_limits(RATINGS, max_jerk=2.0).max_jerk == 2.0
    with pytest.raises(ValueError, match='max_acceleration 2.0'):
        resolve_limits(RATINGS, max_acceleration=2.0)


# --- four jerks and a deceleration limit (issue 24) -------------------------------------------
# A car rated with four jerks (each at most max_jerk, j1 < j4 < j3 < j2) and b < a.
FOUR = rated_limits({'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0,
                     'jerk_start': 0.5, 'jerk_end_accel': 2.0, 'jerk_start_decel': 1.4,
                     'jerk_stop': 0.8, 'max_deceleration': 0.9})


def test_rated_limits_take_0_as_max_jerk_and_max_acceleration():
    """A rating of 0 is as max_jerk (a jerk) or max_acceleration (b): Peters' car to the bit."""
    values = {'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0}
    assert rated_limits({**values, **dict.fromkeys(FOUR_JERK_NAMES, 0.0)}) == RATINGS
    assert rated_limits(values).one_jerk
    assert FOUR.jerks == (0.5, 2.0, 1.4, 0.8) and FOUR.deceleration == 0.9
    assert FOUR.jerk_end_accel is None  # equal to max_jerk: stored as unset


@pytest.mark.parametrize('name', FOUR_JERK_NAMES[:4])
def test_a_jerk_rating_above_max_jerk_is_refused_naming_both(name):
    """max_jerk is the car's largest jerk: at it passes, a float step above it is refused."""
    values = {'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0}
    assert rated_limits({**values, name: 2.0}) == RATINGS
    above = float(np.nextafter(2.0, math.inf))
    with pytest.raises(ValueError) as refused:
        rated_limits({**values, name: above})
    message = str(refused.value)
    for word in (f'{name} {above!r}', 'max_jerk 2.0'):
        assert word in message, message
    # b is no jerk: above max_acceleration is a rating of its own.
    assert rated_limits({**values, 'max_deceleration': 1.5}).deceleration == 1.5


def test_a_four_jerk_request_of_zeros_is_the_ratings():
    assert resolve_limits(FOUR) == FOUR
    assert resolve_limits(FOUR, **dict.fromkeys(FOUR_JERK_NAMES, 0.0)) == FOUR


@pytest.mark.parametrize('name', FOUR_JERK_NAMES)
def test_each_four_jerk_field_at_or_below_its_rating_is_granted(name):
    rating = rating_of(FOUR, name)
    for value in (rating, float(np.nextafter(rating, 0.0)), rating * 1e-3):
        assert rating_of(resolve_limits(FOUR, **{name: value}), name) == value


@pytest.mark.parametrize('name', FOUR_JERK_NAMES)
def test_each_four_jerk_field_above_its_rating_is_refused_naming_it(name):
    rating = rating_of(FOUR, name)
    for value in (float(np.nextafter(rating, math.inf)), rating * 3.0):
        with pytest.raises(ValueError) as refused:
            resolve_limits(FOUR, **{name: value})
        message = str(refused.value)
        for word in (f'{name} {value!r}', 'rating', repr(rating), f'(parameter {name})'):
            assert word in message, message


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, -1.0, -5e-324, '3', None])
@pytest.mark.parametrize('name', FOUR_JERK_NAMES)
def test_a_four_jerk_field_not_a_positive_number_is_refused_naming_it(name, value):
    with pytest.raises(ValueError, match=name):
        resolve_limits(FOUR, **{name: value})


def test_a_request_s_max_jerk_caps_every_jerk():
    """An old client's max_jerk: each jerk min(its rating, max_jerk); b stays the rating's."""
    limits = resolve_limits(FOUR, max_jerk=1.0)
    assert limits.jerks == (0.5, 1.0, 1.0, 0.8) and limits.deceleration == 0.9
    assert resolve_limits(FOUR, max_jerk=0.3).jerks == (0.3, 0.3, 0.3, 0.3)
    assert resolve_limits(FOUR, max_jerk=2.0) == FOUR  # the rating itself: as 0
    # A jerk asked below the request's max_jerk is kept; one above it is refused.
    assert resolve_limits(FOUR, max_jerk=1.0, jerk_start=0.2).jerks == (0.2, 1.0, 1.0, 0.8)
    assert resolve_limits(FOUR, max_jerk=1.0, jerk_end_accel=1.0).jerk_end_accel is None
    above = float(np.nextafter(1.0, math.inf))
    with pytest.raises(ValueError, match=re.escape(
            f"jerk_start_decel {above!r} m/s^3 is above this request's max_jerk 1.0 m/s^3")):
        resolve_limits(FOUR, max_jerk=1.0, jerk_start_decel=above)


def test_one_jerk_ratings_keep_today_s_requests_to_the_bit():
    """Unrated b follows the request's a; unrated jerks follow its j: Peters' car each time."""
    for asked in ({'max_acceleration': 0.5}, {'max_jerk': 1.5}, {'max_velocity': 1.0},
                  {'max_acceleration': 0.7, 'max_jerk': 1.2}):
        limits = resolve_limits(RATINGS, **asked)
        assert limits.one_jerk
        assert limits == LiftLimits(**{name: asked.get(name, getattr(RATINGS, name))
                                       for name in LIMIT_NAMES})
    # b asked of a car without one rated: up to its acceleration rating.
    assert resolve_limits(RATINGS, max_deceleration=0.6).deceleration == 0.6
    with pytest.raises(ValueError, match='max_deceleration 1.5 m/s'):
        resolve_limits(RATINGS, max_deceleration=1.5)
    # A request's a does not move a b the car rates.
    assert resolve_limits(FOUR, max_acceleration=0.5).deceleration == 0.9
