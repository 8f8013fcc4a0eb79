"""Finding the runs in a signal: runs one after another, with and without a rest between.

Known answers from the closed form (``plan_journey``): each run's direction, its start (where
the journey is laid into the signal) and its stop (start + the journey time); gravity is the
signal's own G where a rest before the run lets it be taken, and not taken (None) where the
car left again the instant it stopped.
"""

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.ride.runs import find_runs
import pytest
from support.ride_signals import G, journeys_signal

RATE = 500.0
# The end-to-end recording's pattern: up and down B1 <-> 3 (15.5 m) at j = 2, then at j = 1.
JOURNEYS = [plan_journey(distance, LiftLimits(1.6, 1.0, jerk))
            for jerk in (2.0, 1.0) for distance in (15.5, -15.5)]


@pytest.mark.parametrize('specific_force', [False, True], ids=['kinematic', 'accelerometer'])
@pytest.mark.parametrize('rest', [2.0 / RATE, 0.3, 3.0], ids=['at once', '0.3 s', '3 s'])
def test_runs_one_after_another_are_each_found(rest, specific_force):
    """Each run is found, however soon the next leaves after the stop (the next's speed-up)."""
    t, force, starts = journeys_signal(JOURNEYS, [3.0] + [rest] * 3 + [3.0], RATE)
    z = force[:, 2] if specific_force else force[:, 2] - G
    runs = find_runs(t, z, RATE, specific_force)
    assert [run.direction for run in runs] == ['up', 'down'] * 2
    for run, journey, start in zip(runs, JOURNEYS, starts):
        assert run.start == pytest.approx(start, abs=1.0 / RATE)
        assert run.stop == pytest.approx(start + journey.duration, abs=1.0 / RATE)


@pytest.mark.parametrize('rest, taken', [(2.0 / RATE, False), (0.3, False), (1.0, True),
                                         (3.0, True)], ids=['at once', '0.3 s', '1 s', '3 s'])
def test_gravity_is_taken_only_from_a_rest(rest, taken):
    """Gravity comes from the rest after the previous stop, never from the previous run.

    The rest it is taken from begins 0.1 s after the stop and ends 0.1 s before the start,
    and must be 0.25 s at least: 0.3 s between the runs is too short, 1 s is enough.
    """
    t, force, _ = journeys_signal(JOURNEYS, [3.0] + [rest] * 3 + [3.0], RATE)
    runs = find_runs(t, force[:, 2], RATE, specific_force=True)
    assert runs[0].gravity == pytest.approx(G, abs=1e-12)
    for run in runs[1:]:
        if taken:
            assert run.gravity == pytest.approx(G, abs=1e-12)
        else:
            assert run.gravity is None
