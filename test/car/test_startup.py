"""Where the car rests at start-up (lift_kinematics.car.startup), in process: no node, no DDS."""

import re

from lift_kinematics.car.startup import ignored_initial_floor, start_position, StartupError
from lift_kinematics.plan.floors import Floors
import pytest
from support.constants import FIVE_FLOORS

NO_FLOORS = Floors([], [])


def test_initial_floor_gives_its_height():
    assert start_position(FIVE_FLOORS, '1', 0.0, given=False, measured=False) == 4.5


def test_start_position_given_at_the_initial_floors_height_is_taken():
    assert start_position(FIVE_FLOORS, '1', 4.5, given=True, measured=False) == 4.5


def test_start_position_given_at_another_height_is_refused():
    message = ("start_position 2.0 m and initial_floor '1' (4.5 m) disagree: give one of them "
               "(initial_floor:='' to start at start_position)")
    with pytest.raises(StartupError, match=re.escape(message)):
        start_position(FIVE_FLOORS, '1', 2.0, given=True, measured=False)


def test_no_initial_floor_rests_at_start_position():
    assert start_position(FIVE_FLOORS, '', 2.0, given=True, measured=False) == 2.0


def test_no_initial_floor_and_no_start_position_is_refused_with_floors():
    with pytest.raises(StartupError, match="initial_floor is '' and start_position is not "
                                           'given: say where the car rests at start-up'):
        start_position(FIVE_FLOORS, '', 0.0, given=False, measured=False)


def test_no_floors_rest_at_start_positions_default():
    assert start_position(NO_FLOORS, '', 0.0, given=False, measured=False) == 0.0


def test_an_unknown_initial_floor_is_refused():
    with pytest.raises(StartupError, match='^initial_floor: ') as refused:
        start_position(FIVE_FLOORS, '42', 0.0, given=False, measured=False)
    assert "'42'" in str(refused.value)
    with pytest.raises(StartupError, match='^initial_floor: '):
        start_position(FIVE_FLOORS, '42', 0.0, given=False, measured=True)


def test_a_measured_car_waits_at_the_initial_floor_else_the_lowest_else_0():
    assert start_position(FIVE_FLOORS, '2', 0.0, given=False, measured=True) == 8.0
    assert start_position(FIVE_FLOORS, '', 0.0, given=False, measured=True) == -4.0
    assert start_position(NO_FLOORS, '', 7.0, given=False, measured=True) == 0.0


def test_start_position_is_refused_with_a_measured_car():
    for initial in ('', 'G'):
        with pytest.raises(StartupError, match='start_position is refused with '
                                               'measured_joint_states: the measured car '
                                               'decides where the car is'):
            start_position(FIVE_FLOORS, initial, 0.0, given=True, measured=True)


def test_a_startup_error_is_a_value_error():
    assert issubclass(StartupError, ValueError)


def test_the_initial_floor_is_ignored_when_the_measured_car_is_not_level_there():
    assert ignored_initial_floor(FIVE_FLOORS, '1', 0.25, 0.01) == (
        "initial_floor '1' (4.5 m) is ignored: the measured car is at 0.25 m")
    assert ignored_initial_floor(FIVE_FLOORS, '1', 4.51, 0.01) == ''  # within the tolerance
    assert ignored_initial_floor(FIVE_FLOORS, '1', 4.5 - 0.0101, 0.01) != ''
    assert ignored_initial_floor(FIVE_FLOORS, '', 0.25, 0.01) == ''  # no initial floor
