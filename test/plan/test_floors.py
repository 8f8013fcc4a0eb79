"""Tests of the floor table (plan.floors): validation, nearest and stoppable floors."""

import math

from lift_kinematics.plan.floors import Floors, ROUNDING_M
import numpy as np
import pytest

# A small building: a basement, a tall ground floor, two more.
NAMES = ('B1', 'G', '1', '2')
HEIGHTS = (-4.0, 0.0, 5.5, 9.0)


@pytest.fixture
def floors():
    """Return the small building."""
    return Floors(NAMES, HEIGHTS)


def test_table_is_stored_read_only(floors):
    """Names and heights come back as given; the heights array cannot be written."""
    assert floors.names == NAMES
    np.testing.assert_array_equal(floors.heights, HEIGHTS)
    assert floors.heights.dtype == np.float64
    with pytest.raises(ValueError):
        floors.heights[0] = 1.0
    assert len(floors) == 4
    assert floors.bounds == (-4.0, 9.0)
    assert floors.height('1') == 5.5


def test_no_floors_is_an_unbounded_shaft():
    """An empty table: bounds +-inf, every finite position inside, no floor names."""
    empty = Floors()
    assert len(empty) == 0 and not empty
    assert empty.bounds == (-math.inf, math.inf)
    assert empty.inside(1e300)
    assert empty.nearest(3.0) == '' and empty.at(0.0) == ''
    assert empty.first_at_or_beyond(3.0, 1) == ''
    with pytest.raises(ValueError, match="unknown floor 'G'; the floors are none"):
        empty.height('G')


def test_one_floor_is_a_shaft_of_no_length():
    """A single floor is valid: the shaft is that one height."""
    single = Floors(['G'], [2.0])
    assert single.bounds == (2.0, 2.0)
    assert single.inside(2.0) and not single.inside(2.1)
    assert single.first_at_or_beyond(5.0, 1) == 'G'


@pytest.mark.parametrize('names, heights, words', [
    (('G', '1'), (0.0,), ['floor_names has 2 entries', 'floor_heights has 1']),
    (('G', 1), (0.0, 3.0), ['floor_names[1]', 'non-empty string', '1', "quote names"]),
    (('G', ''), (0.0, 3.0), ['floor_names[1]', "''"]),
    (('G', '1', 'G'), (0.0, 3.0, 6.0), ["floor_names[2] 'G' repeats floor_names[0]"]),
    (('G', '1'), (0.0, math.nan), ['floor_heights[1]', 'finite', 'nan']),
    (('G', '1'), (-math.inf, 0.0), ['floor_heights[0]', '-inf']),
    (('G', '1'), (0.0, True), ['floor_heights[1]', 'True']),
    (('G', '1'), (0.0, '3'), ['floor_heights[1]', "'3'"]),
    (('G', '1'), (3.0, 3.0), ['strictly ascending', "floor '1' at 3.0 m", "floor 'G' at 3.0"]),
    (('G', '1', '2'), (0.0, 6.0, 3.0), ['strictly ascending', "'2' at 3.0 m", "'1' at 6.0"]),
], ids=['lengths', 'int-name', 'empty-name', 'duplicate', 'nan', 'inf', 'bool', 'str',
        'equal', 'descending'])
def test_bad_table_refused_with_reason(names, heights, words):
    """Each kind of bad table raises ValueError naming the entry, the value and the rule."""
    with pytest.raises(ValueError) as error:
        Floors(names, heights)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_unknown_floor_lists_the_floors(floors):
    """height() of a floor not in the table names it and lists the floors."""
    with pytest.raises(ValueError, match="unknown floor '7'; the floors are 'B1', 'G', '1', '2'"):
        floors.height('7')


@pytest.mark.parametrize('position, nearest', [
    (-100.0, 'B1'), (-4.0, 'B1'), (-2.0, 'B1'), (np.nextafter(-2.0, 0.0), 'G'), (0.0, 'G'),
    (2.75, 'G'), (np.nextafter(2.75, 9.0), '1'), (7.25, '1'), (7.26, '2'), (1e6, '2'),
])
def test_nearest_floor_by_height_lower_on_a_tie(floors, position, nearest):
    """The nearest floor by height; exactly half-way, the lower one."""
    assert floors.nearest(position) == nearest


def test_floor_at_position_within_rounding(floors):
    """at(): the floor within ROUNDING_M of the position, else ''."""
    assert floors.at(5.5) == '1'
    assert floors.at(5.5 + 0.9 * ROUNDING_M) == '1' and floors.at(5.5 - 0.9 * ROUNDING_M) == '1'
    assert floors.at(5.5 + 2 * ROUNDING_M) == '' and floors.at(5.5 - 2 * ROUNDING_M) == ''
    assert floors.at(3.0) == ''


def test_inside_the_shaft_up_to_rounding(floors):
    """inside(): between the lowest and highest floor, up to ROUNDING_M either side."""
    assert floors.inside(-4.0) and floors.inside(9.0) and floors.inside(1.0)
    assert floors.inside(9.0 + 0.9 * ROUNDING_M) and floors.inside(-4.0 - 0.9 * ROUNDING_M)
    assert not floors.inside(9.0 + 2 * ROUNDING_M) and not floors.inside(-4.0 - 2 * ROUNDING_M)


@pytest.mark.parametrize('position, direction, floor', [
    (1.0, 1, '1'), (1.0, -1, 'G'),  # between floors: the next one each way
    (5.5, 1, '1'), (5.5, -1, '1'),  # at a floor: that floor, either way
    (5.5 + 0.5 * ROUNDING_M, 1, '1'),  # just past it by rounding: it still counts
    (5.5 - 0.5 * ROUNDING_M, -1, '1'),
    (5.5 + 2 * ROUNDING_M, 1, '2'),  # past it by more than rounding: the next
    (5.5 - 2 * ROUNDING_M, -1, 'G'),
    (9.0 + 0.5 * ROUNDING_M, 1, '2'), (-4.0 - 0.5 * ROUNDING_M, -1, 'B1'),
    (20.0, 1, '2'), (-20.0, -1, 'B1'),  # beyond the last floor: the last floor
])
def test_first_floor_at_or_beyond(floors, position, direction, floor):
    """The first floor at or beyond a (stopping) position in a direction of travel."""
    assert floors.first_at_or_beyond(position, direction) == floor
