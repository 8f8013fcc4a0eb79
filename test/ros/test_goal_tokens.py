"""Tests of the goals' tokens (ros.goals): one per goal request, found by that very message."""

from lift_kinematics.ros.goals import GoalTokens
from lift_kinematics_interfaces.action import GoToFloor


def test_each_goal_has_its_own_token_found_by_its_request():
    tokens = GoalTokens()
    first, second = GoToFloor.Goal(floor='3'), GoToFloor.Goal(floor='3')
    assert first == second  # equal messages, two goals
    made = tokens.new(first), tokens.new(second)
    assert made == (1, 2)
    assert (tokens.of(first), tokens.of(second)) == made
    assert tokens.of(GoToFloor.Goal(floor='3')) is None  # an equal message is not a goal of it


def test_a_forgotten_goal_has_no_token_and_the_others_keep_theirs():
    tokens = GoalTokens()
    first, second = GoToFloor.Goal(floor='1'), GoToFloor.Goal(floor='2')
    tokens.new(first)
    tokens.new(second)
    tokens.forget(first)
    assert (tokens.of(first), tokens.of(second)) == (None, 2)
    tokens.forget(first)  # twice: nothing
    tokens.forget(GoToFloor.Goal(floor='2'))  # an equal message: not the goal's
    assert tokens.of(second) == 2
    assert tokens.new(first) == 3  # a request taken again is a new goal
