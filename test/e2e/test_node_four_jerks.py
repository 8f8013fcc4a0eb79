"""A node rated with four jerks and a deceleration limit (issue 24), over DDS, recorded.

One node under sim time (its own /clock, ticked in lockstep by the test), with the ratings of
the four-jerk session bag (j1 < j4 < j3 < j2, b < a), is recorded while it answers
``~/plan_journey`` (plan-only and started), an ``~/estimate``, goals with four-jerk limits
(one preempted: a re-target from a moving state) and a ``~/stop``. Each response is checked
against the library's own plan of the limits the request resolves to
(:func:`~lift_kinematics.car.ratings.resolve_limits`), exactly; the refusals name their
field; the bag passes check-bag, and fails with one jerk announced otherwise.
"""

import math

from lift_kinematics import plan_journey
from lift_kinematics.car.announcement import announced_limits
from lift_kinematics.car.ratings import four_jerk_fields, resolve_limits
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.srv import EstimateArrival, PlanJourney
import numpy as np
import pytest
from rclpy.action import ActionClient
from std_srvs.srv import Trigger
from support.bags import (check_report, copy_bag, go_to_floor, Lift, read_bag,
                          RecordedClock, Recording, REST_AFTER, TIMEOUT)
from support.car_client import end_ns, height
from support.load_clients import stamp_ns
from support.session_bag import FOUR_JERK_RATINGS as RATINGS

NAME = 'four_jerk_car'
PARAMETERS = {'max_velocity': RATINGS.max_velocity,
              'max_acceleration': RATINGS.max_acceleration, 'max_jerk': RATINGS.max_jerk,
              **four_jerk_fields(RATINGS)}
# A request of an old client: only max_jerk, below three of the four jerk ratings.
OLD_CLIENT_JERK = 8.0
# A goal's own limits: less than each rating.
GOAL_LIMITS = {'jerk_start': 4.0, 'jerk_stop': 7.0, 'max_deceleration': 2.5}


def _plan(lift, **fields):
    return lift.probe.call(lift.plan, PlanJourney.Request(**fields), timeout=TIMEOUT)


def _assert_is_the_librarys(response, journey, period=0.01):
    """Assert a PlanJourney response is ``journey`` exactly: times, peaks, samples."""
    assert response.success, response.message
    assert response.condition == journey.condition
    assert list(response.switch_times) == journey.switch_times.tolist()
    assert response.journey_time == journey.duration
    assert response.peak_velocity == journey.peak_velocity
    assert response.peak_acceleration == max(journey.peak_acceleration,
                                             journey.peak_deceleration)
    samples = journey.sample_uniform(period)
    for name in ('time', 'jerk', 'acceleration', 'velocity', 'position'):
        np.testing.assert_array_equal(getattr(response, name), getattr(samples, name),
                                      err_msg=name)


@pytest.fixture(scope='module')
def scenario(start_lift_node, ros_probe, tmp_path_factory):
    """Run the node's session into a bag; return what the tests look at (a namespace dict)."""
    bag = tmp_path_factory.mktemp('four_jerks') / 'bag'
    topic = f'/{NAME}/clock'
    process = start_lift_node(NAME, params={**PARAMETERS, 'use_sim_time': True,
                                            'publish_markers': False},
                              extra_args=('-r', f'/clock:={topic}'))
    found = {'bag': bag}
    recording = Recording(bag, '--node', f'/{NAME}')
    try:
        lift = recording.driver = Lift(ros_probe, process, RecordedClock(ros_probe, topic))
        recording.wait_ready()
        recording.wait_streams(lift)
        found.update(_session(lift, ros_probe, process))
    finally:
        code = recording.stop()
    assert code == 0, recording.output_text()
    found['journeys'] = [message for _, message in read_bag(bag)[f'/{NAME}/journey']]
    yield found
    found['lift'].stop()


def _session(lift, probe, process):
    """Make the session's requests in order; return their answers."""
    out = {'lift': lift}
    out['rated'] = _plan(lift, distance=7.0)
    out['old_client'] = _plan(lift, distance=7.0, max_jerk=OLD_CLIENT_JERK)
    out['refused'] = {
        'jerk_start': _plan(lift, distance=3.0, jerk_start=6.5),
        'max_deceleration': _plan(lift, distance=3.0, max_deceleration=3.5),
        'jerk_stop': _plan(lift, distance=3.0, max_jerk=8.0, jerk_stop=9.0),
        'jerk_end_accel': _plan(lift, distance=3.0, jerk_end_accel=math.nan),
    }
    out['parameters'] = {
        'above max_jerk': probe.set_parameters(process.fqn, jerk_start=20.0)[0],
        'a string': probe.set_parameters(process.fqn, jerk_stop='9')[0],
        'negative': probe.set_parameters(process.fqn, max_deceleration=-1.0)[0],
        'nan': probe.set_parameters(process.fqn, jerk_start_decel=math.nan)[0],
    }
    out['after_refusals'] = probe.get_parameters(process.fqn, *PARAMETERS)
    # 1 JOURNEY from G (0 m) to floor 1 (4.5 m), under the ratings.
    started = _plan(lift, distance=4.5, start=True)
    assert started.success, started.message
    lift.wait_progress(started.journey_id, started.journey_time + REST_AFTER)
    out['started'] = started
    # An estimate, then at the same instant of the (standing) clock the goal it estimates.
    estimate = probe.client(EstimateArrival, process.topic('estimate'))
    out['estimate'] = probe.call(estimate, EstimateArrival.Request(floors=['3'], **GOAL_LIMITS))
    out['goal'] = go_to_floor(probe, process, '3', lift.wait_until, **GOAL_LIMITS)  # 2 GOAL
    # 3 GOAL down, preempted once moving by 4 RETARGET back up: a re-target in motion.
    action = ActionClient(probe.node, GoToFloor, process.topic('go_to_floor'))
    try:
        assert action.wait_for_server(timeout_sec=TIMEOUT)
        sent = action.send_goal_async(GoToFloor.Goal(floor='B1'))
        assert probe.spin_until(sent.done, TIMEOUT)
        lift.wait_until(lambda: abs(lift.stream.messages[-1].velocity) >= 1.5, 'no speed')
        out['retarget'] = go_to_floor(probe, process, '5', lift.wait_until,
                                      max_jerk=OLD_CLIENT_JERK)
        preempted = sent.result().get_result_async()
        assert probe.spin_until(preempted.done, TIMEOUT)
        out['preempted'] = preempted.result().result
    finally:
        action.destroy()
    # 5 JOURNEY down, stopped by 6 STOP while it speeds up.
    long = _plan(lift, distance=-15.0, start=True)
    assert long.success, long.message
    lift.wait_progress(long.journey_id, 1.0)
    out['stop'] = probe.call(probe.client(Trigger, process.topic('stop')), Trigger.Request())
    lift.wait_until(lambda: lift.stream.messages[-1].velocity == 0.0, 'the stop did not end')
    lift.advance(REST_AFTER)
    return out


def test_plan_journey_is_the_librarys_under_the_ratings(scenario):
    """A request of zeros is the four-jerk ratings' journey, every phase time exact."""
    journey = plan_journey(7.0, RATINGS)
    assert journey.case == 'mixed' or journey.condition in 'ABC'
    _assert_is_the_librarys(scenario['rated'], journey)


def test_an_old_client_s_max_jerk_caps_every_jerk(scenario):
    """Only max_jerk 8 (below j2, j3, j4's ratings, above j1's): (6, 8, 8, 8), b = 3."""
    limits = resolve_limits(RATINGS, max_jerk=OLD_CLIENT_JERK)
    assert limits.jerks == (6.0, 8.0, 8.0, 8.0) and limits.deceleration == 3.0
    _assert_is_the_librarys(scenario['old_client'], plan_journey(7.0, limits))


@pytest.mark.parametrize('field, words', [
    ('jerk_start', ('jerk_start 6.5', 'rating', '6.0')),
    ('max_deceleration', ('max_deceleration 3.5', 'rating', '3.0')),
    ('jerk_stop', ('jerk_stop 9.0', "this request's max_jerk 8.0")),
    ('jerk_end_accel', ('jerk_end_accel', 'finite')),
])
def test_requests_above_a_rating_are_refused_naming_the_field(scenario, field, words):
    response = scenario['refused'][field]
    assert not response.success
    for word in words:
        assert word in response.message, response.message


@pytest.mark.parametrize('case, words', [
    ('above max_jerk', ('jerk_start 20.0', 'max_jerk 16.0')),
    ('a string', ("expected 'Type.DOUBLE' got 'Type.STRING'",)),  # rclpy's, for one name
    ('negative', ('max_deceleration',)),
    ('nan', ('jerk_start_decel', 'out of range', 'nan')),
])
def test_bad_four_jerk_parameters_are_refused_naming_them(scenario, case, words):
    result = scenario['parameters'][case]
    assert not result.successful
    for word in words:
        assert word in result.reason, result.reason
    assert scenario['after_refusals'] == PARAMETERS  # each left as it was


def test_estimate_is_the_goal_s_arrival_to_the_ns(scenario):
    """The estimate and the goal, taken at one instant, under the goal's four-jerk limits."""
    estimate, journeys = scenario['estimate'], _journeys(scenario)
    goal = next(j for j in journeys if j.journey_id == 2)
    assert estimate.success and list(estimate.error) == [''], estimate.message
    assert stamp_ns(estimate.arrival_stamp[0]) == end_ns(goal)
    limits = announced_limits(goal)
    assert limits == resolve_limits(RATINGS, **GOAL_LIMITS)
    assert limits.jerks == (4.0, 16.0, 12.0, 7.0) and limits.deceleration == 2.5
    assert scenario['goal'].success and scenario['goal'].floor == '3'
    assert scenario['goal'].position == height('3')


def test_every_motion_is_announced_with_its_four_jerks(scenario):
    """Journey, goal, re-target, the preempted goal and the stop each carry j1..j4 and b."""
    journeys = _journeys(scenario)
    kinds = [j.kind for j in journeys]
    assert kinds == [1, 2, 2, 3, 1, 5], kinds
    assert not scenario['preempted'].success and 'preempted' in scenario['preempted'].message
    assert scenario['retarget'].success and scenario['retarget'].floor == '5'
    assert scenario['stop'].success, scenario['stop'].message
    wanted = {1: RATINGS, 2: resolve_limits(RATINGS, **GOAL_LIMITS), 3: RATINGS,
              4: resolve_limits(RATINGS, max_jerk=OLD_CLIENT_JERK), 5: RATINGS, 6: RATINGS}
    for journey in journeys:
        assert announced_limits(journey) == wanted[journey.journey_id], journey
        assert {name: getattr(journey, name) for name in four_jerk_fields(RATINGS)} == \
            four_jerk_fields(wanted[journey.journey_id])


def test_the_bag_passes_check_bag(scenario):
    report, text = check_report(scenario['bag'])
    assert not report.problems, text
    assert 'journey 1: condition' in text and 'j1..j4 = 6, 16, 12, 9 m/s^3, b = 3 m/s^2' in text


@pytest.mark.parametrize('field, factor', [('jerk_start', 0.5), ('jerk_stop', 1.1),
                                           ('max_deceleration', 0.9)])
def test_a_jerk_announced_otherwise_fails(scenario, tmp_path, field, factor):
    """The goal (journey 2) announced with one of its four-jerk limits changed: it fails."""
    def change(topic, index, message):
        if topic.endswith('/journey') and message.journey_id == 2:
            return type(message)(**{**_fields(message),
                                    field: getattr(message, field) * factor})
        return message
    report, text = check_report(copy_bag(scenario['bag'], tmp_path / 'bag', change))
    assert any('journey 2' in problem for problem in report.problems), text


def _fields(message):
    return {name: getattr(message, name) for name in message.__dataclass_fields__}


def _journeys(scenario):
    """Return the ~/journey messages of the bag, in order."""
    return scenario['journeys']
