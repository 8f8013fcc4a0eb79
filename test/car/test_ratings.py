"""The car's ratings bind every request (lift_kinematics.car.ratings; no ROS)."""

import math

from lift_kinematics import LiftLimits
from lift_kinematics.car.ratings import LIMIT_NAMES, resolve_limits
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
