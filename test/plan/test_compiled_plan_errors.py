"""The compiled plan_move's errors: only the declining ones are left to the Python reference.

Where plan_journey fails inside the compiled plan_move (one jerk or four, from rest, or a
four-jerk reversal from a moving state), the compiled plan declines to the Python reference
for ValueError, ZeroDivisionError and OverflowError (the reference raises them again, its
message the answer), and propagates any other error at once (MemoryError,
KeyboardInterrupt): never swallowed, never the whole plan run twice. plan_journey's full path
is replaced by a reference that counts its calls and raises; the distances are beyond the
quick paths (1.7e308 m), so every plan_journey call reaches it (the real full path plans
them, as the Python reference does).
"""

import pytest

from lift_kinematics import LiftLimits, MotionState, plan_move
from lift_kinematics.plan import journey, move

_quick_plan = pytest.importorskip('lift_kinematics.plan._quick_plan')

ONE = LiftLimits(2.5, 1.0, 2.0)
FOUR = LiftLimits(2.5, 1.0, 2.0, jerk_start=0.7, jerk_end_accel=3.0, jerk_start_decel=1.2,
                  jerk_stop=0.9, max_deceleration=0.8)
FAR = 1.7e308
CASES = {  # (state, target, limits): each reaches plan_journey's full path
    'one jerk from rest': (MotionState(0.0, 0.0, 0.0), FAR, ONE),
    'four jerks from rest': (MotionState(0.0, 0.0, 0.0), FAR, FOUR),
    'four-jerk reversal': (MotionState(0.0, 1.0, 0.2), -FAR, FOUR),
}


class _Failing:
    """A plan_journey full path that raises ``error`` and counts its calls."""

    def __init__(self, error):
        self.error, self.calls = error, 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        raise self.error('planted by the test')


@pytest.fixture
def failing_reference():
    """Bind a _Failing full path to the compiled plan_journey; the real one again after."""
    def bind(error):
        failing = _Failing(error)
        _quick_plan.bind_plan_journey(journey.Journey, journey.FourJerkJourney, failing)
        return failing
    try:
        yield bind
    finally:
        _quick_plan.bind_plan_journey(journey.Journey, journey.FourJerkJourney,
                                      journey._plan_journey_python)


# Each error and how often plan_journey's full path runs: the compiled plan's own call, then
# the Python reference's where the compiled plan declines (the three declining errors).
CALLS = {MemoryError: 1, KeyboardInterrupt: 1, RuntimeError: 1, ValueError: 2,
         ZeroDivisionError: 2, OverflowError: 2}


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('error', CALLS)
def test_only_declining_errors_go_to_the_reference(failing_reference, case, error):
    failing = failing_reference(error)
    with pytest.raises(error, match='planted by the test'):
        plan_move(*CASES[case])
    assert failing.calls == CALLS[error]


@pytest.mark.parametrize('case', CASES)
def test_the_real_full_path_plans_them(case):
    state, target, limits = CASES[case]
    motion, reference = plan_move(state, target, limits), move._plan_move_python(*CASES[case])
    assert motion.end_position == reference.end_position == target
    assert motion.duration == reference.duration
    assert motion.journey == reference.journey
