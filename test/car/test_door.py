"""Tests of the car's door (lift_kinematics.car.door): exact instants, reversals, bad input.

Every transition is checked at its instant and 1 ns either side; seeded random request
sequences are checked against a reference model written here: the door's position in [0, 1]
in exact rationals (fractions.Fraction), integrated from request to request, and its state
read from the position by definition (OPEN when the position has reached 1).
"""

from fractions import Fraction
import math
import random

from lift_kinematics.car.door import (
    CLOSED, CLOSING, Door, OPEN, OPENING, seconds_to_ns, Transition)
from lift_kinematics.plan import defaults
from lift_kinematics.plan.door_times import MAX_DOOR_TIME
import numpy as np
import pytest
from support.constants import NS

T0 = 1_000 * NS  # the clock does not start at 0


def around(door, instant_ns):
    """Return the door's states at ``instant_ns`` - 1, at it, and + 1."""
    return tuple(door.state(instant_ns + k) for k in (-1, 0, 1))


def test_starts_closed_with_the_defaults():
    """A new door is CLOSED from its start instant, with the library's default times."""
    door = Door(start_ns=T0)
    assert (door.open_time, door.close_time) == (defaults.DOOR_OPEN_TIME,
                                                 defaults.DOOR_CLOSE_TIME) == (2.5, 3.0)
    assert door.state(T0) == door.state(T0 + 100 * NS) == CLOSED
    assert door.fraction(T0) == 0.0
    assert door.when_closed() == T0 and door.when_open() is None
    assert door.transitions == ()


@pytest.mark.parametrize('open_time, close_time, opening_ns, closing_ns', [
    (2.5, 3.0, 2_500_000_000, 3_000_000_000),
    (0.3, 0.1, 300_000_000, 100_000_000),  # floats just below and just above the decimal
    (1e-9, 2e-9, 1, 2),
    (2.7182818284, 3.1415926535, 2_718_281_828, 3_141_592_654),
])
def test_full_motions_end_at_their_exact_instants(open_time, close_time, opening_ns,
                                                  closing_ns):
    """Open then close: each transition at start + the time in ns, not 1 ns earlier."""
    door = Door(open_time, close_time, T0).open(T0)
    opened = T0 + opening_ns
    assert door.when_open() == opened and door.when_closed() is None
    assert door.state(T0) == OPENING
    assert around(door, opened) == (OPENING, OPEN, OPEN)
    assert door.fraction(opened - 1) == (opening_ns - 1) / opening_ns
    assert door.fraction(opened) == 1.0
    assert door.transitions == ((T0, OPENING), (opened, OPEN))
    start = opened + 7
    door = door.close(start)
    closed = start + closing_ns
    assert door.when_closed() == closed and door.when_open() is None
    assert around(door, closed) == (CLOSING, CLOSED, CLOSED)
    assert door.fraction(closed - 1) == 1 / closing_ns and door.fraction(closed) == 0.0
    assert door.transitions == ((T0, OPENING), (opened, OPEN), (start, CLOSING),
                                (closed, CLOSED))


@pytest.mark.parametrize('seconds, expected_ns', [
    (0.3, 300_000_000),  # 0.29999999999999998890 s: floor would give 299999999
    (0.1, 100_000_000),  # 0.10000000000000000555 s: ceil would give 100000001
    (1 / 1024, 976_562),  # exactly 976562.5 ns: a tie, to even
    (3 / 1024, 2_929_688),  # exactly 2929687.5 ns: a tie, to even
    (0.0, 0),
    (MAX_DOOR_TIME, 3_600 * NS),
])
def test_times_round_to_the_nearest_ns(seconds, expected_ns):
    """A time in s becomes the nearest ns of the float's exact value, ties to even."""
    assert seconds_to_ns(seconds) == expected_ns
    assert Door(seconds, seconds).opening_ns == expected_ns


def test_close_while_opening_takes_the_elapsed_fraction_of_the_close_time():
    """1.0 s into a 2.5 s opening the door is 0.4 open: closed 0.4 * 3.0 = 1.2 s later."""
    door = Door(2.5, 3.0, T0).open(T0)
    door = door.close(T0 + NS)
    assert door.fraction(T0 + NS) == 0.4
    assert door.when_closed() == T0 + NS + 1_200_000_000
    assert around(door, door.when_closed()) == (CLOSING, CLOSED, CLOSED)
    assert door.transitions == ((T0, OPENING), (T0 + NS, CLOSING),
                                (T0 + 2_200_000_000, CLOSED))  # the OPEN never happened


def test_open_while_closing_takes_the_elapsed_fraction_of_the_open_time():
    """1.5 s into a 3.0 s closing the door is half open: open 0.5 * 2.5 = 1.25 s later."""
    door = Door(2.5, 3.0, T0).open(T0)
    closing = T0 + 10 * NS
    door = door.close(closing).open(closing + 1_500_000_000)
    assert door.fraction(closing + 1_500_000_000) == 0.5
    assert door.when_open() == closing + 2_750_000_000
    assert around(door, door.when_open()) == (OPENING, OPEN, OPEN)
    assert [t.state for t in door.transitions] == [OPENING, OPEN, CLOSING, OPENING, OPEN]


def test_repeated_reversals():
    """Close 1 s into opening, open 0.6 s later, close again: fractions add up exactly.

    Opening 2.5 s, closing 3.0 s: 0.4 open at 1 s; 0.6 s of closing takes 0.2 off (0.2 open);
    opening again 0.5 s adds 0.2 (0.4 open); closing from 0.4 takes 1.2 s.
    """
    door = Door(2.5, 3.0, T0).open(T0).close(T0 + NS)
    door = door.open(T0 + 1_600_000_000)
    assert door.fraction(T0 + 1_600_000_000) == 0.2
    assert door.when_open() == T0 + 1_600_000_000 + 2_000_000_000  # 0.8 of 2.5 s
    door = door.close(T0 + 2_100_000_000)
    assert door.fraction(T0 + 2_100_000_000) == 0.4
    assert door.when_closed() == T0 + 3_300_000_000
    assert around(door, T0 + 3_300_000_000) == (CLOSING, CLOSED, CLOSED)
    assert [t.instant_ns - T0 for t in door.transitions] == [
        0, NS, 1_600_000_000, 2_100_000_000, 3_300_000_000]


def test_a_reversal_that_ends_between_two_ns_ends_at_the_next():
    """1 ns of a 2.5 s opening, then a 3.0 s closing: 1.2 ns exactly, so CLOSED at +2 ns."""
    door = Door(2.5, 3.0, T0).open(T0).close(T0 + 1)
    assert door.when_closed() == T0 + 3
    assert door.state(T0 + 2) == CLOSING and door.fraction(T0 + 2) > 0.0
    assert door.state(T0 + 3) == CLOSED and door.fraction(T0 + 3) == 0.0


def test_requests_that_change_nothing_return_the_same_door():
    """Open while OPENING or OPEN, close while CLOSED or CLOSING: the same door."""
    closed = Door(2.5, 3.0, T0)
    assert closed.close(T0 + NS) is closed
    opening = closed.open(T0)
    assert opening.open(T0 + NS) is opening  # not a restart of the opening
    assert opening.open(T0 + 100 * NS) is opening  # OPEN by then
    closing = opening.close(T0 + 100 * NS)
    assert closing.close(T0 + 101 * NS) is closing
    assert closing.close(T0 + 1_000 * NS) is closing  # CLOSED by then


def test_a_request_at_the_instant_of_a_transition():
    """Told to close at the instant it is OPEN, the door is OPEN then CLOSING at that ns."""
    door = Door(2.5, 3.0, T0).open(T0)
    opened = T0 + 2_500_000_000
    door = door.close(opened)
    assert door.transitions == ((T0, OPENING), (opened, OPEN), (opened, CLOSING),
                                (opened + 3 * NS, CLOSED))
    assert door.state(opened) == CLOSING and door.fraction(opened) == 1.0


def test_a_reversal_at_the_instant_a_motion_started_is_immediate():
    """Opened and closed at one instant: OPENING then CLOSED at that ns, no CLOSING."""
    door = Door(2.5, 3.0, T0).open(T0).close(T0)
    assert door.transitions == ((T0, OPENING), (T0, CLOSED))
    assert door.state(T0) == CLOSED and door.when_closed() == T0


@pytest.mark.parametrize('open_time, close_time', [(0.0, 3.0), (2.5, 0.0), (0.0, 0.0)])
def test_zero_times_jump_to_the_end_state(open_time, close_time):
    """A zero time goes straight to OPEN (or CLOSED) at the request, no OPENING (CLOSING)."""
    door = Door(open_time, close_time, T0).open(T0)
    opened = T0 + seconds_to_ns(open_time)
    assert door.when_open() == opened
    assert door.state(opened) == OPEN and door.fraction(opened) == 1.0
    if open_time == 0.0:
        assert door.transitions == ((T0, OPEN),)
    else:
        assert door.state(opened - 1) == OPENING
    door = door.close(opened + NS)
    closed = opened + NS + seconds_to_ns(close_time)
    assert door.when_closed() == closed
    assert door.state(closed) == door.state(closed + 1) == CLOSED
    if close_time == 0.0:
        assert door.transitions[-1] == (opened + NS, CLOSED)
        assert door.transitions[-2].state == OPEN
    else:
        assert door.state(closed - 1) == CLOSING


def test_close_while_opening_with_a_zero_close_time():
    """With a zero close time the reversal is immediate, from wherever the door is."""
    door = Door(2.5, 0.0, T0).open(T0).close(T0 + NS)
    assert door.transitions[-1] == (T0 + NS, CLOSED) and door.state(T0 + NS) == CLOSED


def test_forget_drops_the_published_transitions_only():
    """forget(t) drops transitions at or before t; the door's behaviour is unchanged."""
    door = Door(2.5, 3.0, T0).open(T0).close(T0 + 2_500_000_000)
    kept = door.forget(T0 + 2_500_000_000)
    assert kept.transitions == ((T0 + 5_500_000_000, CLOSED),)
    assert kept.when_closed() == door.when_closed()
    assert [kept.state(T0 + k * NS) for k in range(3, 7)] == \
        [door.state(T0 + k * NS) for k in range(3, 7)]
    assert door.forget(T0 - 1) == door and door.forget(T0 + 6 * NS).transitions == ()


def test_numpy_numbers_are_accepted():
    """Numpy scalars work as times and instants (a clock may hand out numpy ints)."""
    door = Door(np.float64(2.5), np.float32(3.0), np.int64(T0)).open(np.int64(T0))
    assert door.when_open() == T0 + 2_500_000_000 and type(door.when_open()) is int
    assert door.close_time == 3.0 and type(door.close_time) is float


@pytest.mark.parametrize('value', [0.0, -0.0, MAX_DOOR_TIME, 3])
def test_door_times_at_the_bounds_are_accepted(value):
    """0, -0.0 and MAX_DOOR_TIME (and whole numbers) are door times."""
    assert Door(value, value).open_time == float(value)


@pytest.mark.parametrize('value, error, message', [
    (math.nan, ValueError, 'door_open_time must be finite, got nan'),
    (math.inf, ValueError, 'door_open_time must be finite, got inf'),
    (-math.inf, ValueError, 'door_open_time must be finite, got -inf'),
    (-1.0, ValueError, 'door_open_time must be >= 0, got -1.0'),
    (-5e-324, ValueError, 'door_open_time must be >= 0'),
    (np.nextafter(MAX_DOOR_TIME, math.inf), ValueError, 'must be at most 3600 s'),
    (10**400, ValueError, 'must be at most 3600 s'),  # float() overflows
    ('2.5', TypeError, "door_open_time must be a number of seconds, got '2.5' (str)"),
    (None, TypeError, 'got None (NoneType)'),
    (True, TypeError, 'got True (bool)'),
    (1j, TypeError, '(complex)'),
])
def test_bad_door_times_are_clear_errors(value, error, message):
    """A bad door_open_time (or door_close_time) names itself and the value."""
    with pytest.raises(error) as raised:
        Door(value, 3.0)
    assert message in str(raised.value)
    with pytest.raises(error) as raised:
        Door(2.5, value)
    assert 'door_close_time' in str(raised.value)


@pytest.mark.parametrize('instant, error, message', [
    (T0 - 1, ValueError, 'before the door\'s last change'),
    (float(T0), TypeError, 'now_ns must be a whole number of ns'),
    (True, TypeError, 'now_ns must be a whole number of ns, got True (bool)'),
    ('0', TypeError, '(str)'),
])
def test_bad_instants_are_clear_errors(instant, error, message):
    """Every request and query refuses a non-integer instant or one before the last change."""
    door = Door(2.5, 3.0, T0)
    for call in (door.open, door.close, door.state, door.fraction):
        with pytest.raises(error) as raised:
            call(instant)
        assert message in str(raised.value)


def test_bad_internal_state_is_refused():
    """The dataclass's own fields are checked too (it is built by dataclasses.replace)."""
    with pytest.raises(ValueError, match="target must be 'OPEN' or 'CLOSED'"):
        Door(2.5, 3.0, T0, OPENING)
    with pytest.raises(ValueError, match='start_position must be 0 to 15000000000'):
        Door(2.5, 3.0, T0, OPEN, 15_000_000_001)


# ---------------------------------------------------------------------- reference model
class ReferenceDoor:
    """The door as a position in [0, 1] in exact rationals, moving at 1/T per ns."""

    def __init__(self, opening_ns, closing_ns, start_ns):
        """Make a closed door at ``start_ns``; times in whole ns."""
        self.times = {OPEN: opening_ns, CLOSED: closing_ns}
        self.target = CLOSED
        self.since = start_ns  # instant of the last change of direction
        self.position = Fraction(0)  # at ``since``
        self.transitions = []

    def position_at(self, instant):
        """Return the exact position at ``instant``, clamped to [0, 1]."""
        duration = self.times[self.target]
        if duration == 0:
            return Fraction(1 if self.target == OPEN else 0)
        step = Fraction(instant - self.since, duration)
        if self.target == OPEN:
            return min(self.position + step, Fraction(1))
        return max(self.position - step, Fraction(0))

    def state_at(self, instant):
        """Return the state by definition: at the end once the position has reached it."""
        position = self.position_at(instant)
        if self.target == OPEN:
            return OPEN if position == 1 else OPENING
        return CLOSED if position == 0 else CLOSING

    def end(self):
        """Return the exact (rational) instant the current motion reaches its end."""
        left = 1 - self.position if self.target == OPEN else self.position
        return self.since + left * self.times[self.target]

    def request(self, instant, target):
        """Go to ``target`` from where the door is at ``instant``."""
        if target == self.target:
            return
        self.transitions = [t for t in self.transitions if t[0] <= instant]
        self.position = self.position_at(instant)
        self.target, self.since = target, instant
        end = self.end()
        if end > instant:
            self.transitions.append((instant, OPENING if target == OPEN else CLOSING))
        self.transitions.append((math.ceil(end), target))


TIMES = [0.0, 1e-9, 2e-9, 7e-9, 0.3, 2.5, 3.0, 2.7182818284, 4.123456789]


@pytest.mark.parametrize('seed', range(200))
def test_random_requests_match_the_reference_model(seed):
    """Seeded random open/close sequences: state, fraction and transitions at every probe.

    Requests come at the same instant, 1 ns apart, at random, and at the reference's end
    instant -1/0/+1 ns; probes at each request and around every end. A second door, told the
    same, is published as a node would (at each request, every transition up to then, then
    forgotten): what it publishes is the first door's transitions, in order.
    """
    rng = random.Random(seed)
    open_time, close_time = rng.choice(TIMES), rng.choice(TIMES)
    door = Door(open_time, close_time, T0)
    reference = ReferenceDoor(door.opening_ns, door.closing_ns, T0)
    longest = max(door.opening_ns, door.closing_ns, 1)
    published_door, published = door, []
    now = T0
    for _ in range(40):
        end = reference.end()
        choice = rng.random()
        if choice < 0.1:
            gap = 0
        elif choice < 0.2:
            gap = 1
        elif choice < 0.5 and end > now:
            gap = math.ceil(end) - now + rng.choice((-1, 0, 1))
        else:
            gap = rng.randrange(int(1.5 * longest) + 2)
        now += max(gap, 0)
        probes = {now, now + 1, math.floor(end) - 1, math.floor(end), math.ceil(end),
                  math.ceil(end) + 1}
        for probe in sorted(p for p in probes if p >= reference.since):
            assert door.state(probe) == reference.state_at(probe), (seed, probe)
            assert door.fraction(probe) == float(reference.position_at(probe)), (seed, probe)
        target = rng.choice((OPEN, CLOSED))
        door = door.open(now) if target == OPEN else door.close(now)
        published.extend(t for t in published_door.transitions if t.instant_ns <= now)
        published_door = published_door.forget(now)
        published_door = published_door.open(now) if target == OPEN else \
            published_door.close(now)
        reference.request(now, target)
        assert door.transitions == tuple(Transition(*t) for t in reference.transitions)
        expected_end = math.ceil(reference.end())
        assert (door.when_open(), door.when_closed()) == (
            (expected_end, None) if target == OPEN else (None, expected_end))
    assert tuple(published) + published_door.transitions == door.transitions
