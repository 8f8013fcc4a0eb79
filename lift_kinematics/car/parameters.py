"""The lift node's parameters: one table, the one place each is written (ROS-free).

Each row (a :class:`~lift_kinematics.car.schema.Spec`) gives a parameter's type, default,
range, unit, description, rules and who applies a change. From it the node declares and
checks its parameters and hands each change to who applies it
(:mod:`lift_kinematics.ros.parameters`); the car's controller reads its rules (> 0, refused
while the car or the door moves); ``config/lift_kinematics.yaml`` holds every default it
marks ``in_config`` and the table in ``docs/node.md`` is written from it
(``tools/parameter_docs.py``), both checked by ``test/ros/test_parameters.py``. The ratings,
the sample period and the door times default to the library's
(:mod:`lift_kinematics.plan.defaults`).
"""

from lift_kinematics.car.schema import (
    CAR, CAR_MOVES, DOOR_MOVES, NODE, OUTPUTS, Spec, STARTUP, STREAM)
from lift_kinematics.car.door_motion import (
    check_door_type, DOOR_LOCK_TOLERANCE, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK,
    DOOR_MAX_VELOCITY, MAX_DOOR_WIDTH)
from lift_kinematics.plan import defaults
from lift_kinematics.plan.door_times import check_door_time, MAX_DOOR_TIME

# Wall seconds a node looks for another of its name before it serves: a running participant
# is discovered at once or at its next announcement, every 3 s in Fast DDS
# (lift_kinematics/ros/duplicates.py).
DISCOVERY_WAIT_S = 3.5


def _rating(default, symbol, what, unit, high):
    """Return the row of a rated limit: > 0, up to ``high``, for the next motion planned."""
    return Spec(type='double', default=default, unit=unit, low=0.0, high=high, low_open=True,
                applies=(CAR,),
                description=f'{symbol}: {what}, which no request may exceed; a change applies '
                'to the next motion')


def _phase_rating(symbol, what, unit, high, instead):
    """Return the row of a four-jerk rating (issue 24): 0 = ``instead``, else > 0, to ``high``."""
    return Spec(type='double', default=0.0, unit=unit, low=0.0, high=high, applies=(CAR,),
                description=f'{symbol}: {what}, which no request may exceed; 0: as {instead}; '
                'a change applies to the next motion')


def _switch(description):
    """Return the row of a switch of a standard output, on by default."""
    return Spec(type='bool', default=True, applies=(OUTPUTS,), description=description)


def _door_time(default, description):
    """Return the row of a door time: 0 to MAX_DOOR_TIME s, refused while the door moves."""
    return Spec(type='double', default=default, unit='s', low=0.0, high=MAX_DOOR_TIME,
                check=check_door_time, refused_while=DOOR_MOVES, applies=(CAR,),
                description=description)


def _door_limit(default, what, unit, high):
    """Return the row of a door panel limit (> 0), read at start-up."""
    return Spec(type='double', default=default, unit=unit, low=0.0, high=high, low_open=True,
                applies=STARTUP,
                description=f"the door panels' {what} limit, with door_width > 0")


def _threshold(default, unit, high, description):
    """Return the row of a threshold of the measured car (> 0; it judges what comes next)."""
    return Spec(type='double', default=default, unit=unit, low=0.0, high=high, low_open=True,
                applies=(CAR,), description=description)


PARAMETERS = {
    'max_velocity': _rating(defaults.MAX_VELOCITY, 'v', 'the rated speed', 'm/s', 100.0),
    'max_acceleration': _rating(defaults.MAX_ACCELERATION, 'a', 'the rated acceleration',
                                'm/s^2', 100.0),
    'max_jerk': _rating(defaults.MAX_JERK, 'j', 'the rated jerk', 'm/s^3', 1000.0),
    # Four jerks and a deceleration limit (issue 24; docs/four_jerks.md): each jerk at most
    # max_jerk, the car's largest (lift_kinematics/car/ratings.py: rated_limits).
    'jerk_start': _phase_rating('j1', 'the rated jerk raising the acceleration from rest '
                                '("Acc ini jerk")', 'm/s^3', 1000.0, 'max_jerk'),
    'jerk_end_accel': _phase_rating('j2', 'the rated jerk ending the acceleration at the peak '
                                    'speed ("Acc end jerk")', 'm/s^3', 1000.0, 'max_jerk'),
    'jerk_start_decel': _phase_rating('j3', 'the rated jerk starting the deceleration ("Dec '
                                      'ini jerk")', 'm/s^3', 1000.0, 'max_jerk'),
    'jerk_stop': _phase_rating('j4', 'the rated jerk ending the deceleration at the stop, the '
                               'final approach ("Dec end jerk")', 'm/s^3', 1000.0, 'max_jerk'),
    'max_deceleration': _phase_rating('b', 'the rated deceleration', 'm/s^2', 100.0,
                                      'max_acceleration'),
    'publish_rate': Spec(
        type='double', default=100.0, unit='Hz', low=1.0, high=1000.0, applies=(STREAM,),
        description='rate of ~/reference and ~/reference_velocity; a change applies at once'),
    'sample_period': Spec(
        type='double', default=defaults.SAMPLE_PERIOD, unit='s', low=0.0, high=10.0,
        low_open=True, applies=(CAR,),
        description='default period of the samples ~/plan_journey returns'),
    'max_samples': Spec(type='int', default=100000, low=1, high=1000000, applies=(CAR,),
                        description='most samples one ~/plan_journey response may hold'),
    'start_position': Spec(
        type='double', default=0.0, unit='m', refused_while=CAR_MOVES, applies=(CAR, NODE),
        in_config=False,
        description="the car's position at rest, inside the shaft: a set re-homes the car "
        'there (the stream back to journey_id 0); refused with measured_joint_states; at '
        "start-up only with initial_floor '' or at that floor's height"),
    'frame_id': Spec(type='string', default='lift_shaft', not_empty=True,
                     refused_while=CAR_MOVES, applies=(CAR, NODE),
                     description='header.frame_id of published messages, from the next one'),
    'floor_names': Spec(
        type='string_array',
        default=['B1', 'G', '1', '2', '3', '4', '5', '6', '7', '8', '9', '10'],
        applies=STARTUP,
        description="names of the floors, lowest first, unique, not empty (strings: quote "
        "names such as '1' in YAML); empty: no floors, an unbounded shaft"),
    'floor_heights': Spec(
        type='double_array', unit='m',
        default=[-4.0, 0.0, 4.5, 8.0, 11.5, 15.0, 18.5, 22.0, 25.5, 29.0, 32.5, 36.0],
        applies=STARTUP,
        description="heights of the floors (floats, finite, strictly ascending, one per "
        "name); the lowest and highest bound the car's travel"),
    'initial_floor': Spec(
        type='string', default='G', applies=STARTUP,
        description="floor the car rests at at start-up, one of floor_names ('': at "
        'start_position)'),
    'joint_name': Spec(
        type='string', default='lift_car_joint', not_empty=True, refused_while=CAR_MOVES,
        applies=(CAR, NODE, OUTPUTS),
        description="joint of ~/joint_trajectory and ~/joint_states, and the measured car's"),
    'publish_joint_trajectory': _switch('publish ~/joint_trajectory for each motion'),
    'publish_joint_states': _switch('publish ~/joint_states at publish_rate'),
    'publish_velocity_command': _switch('publish ~/velocity_command at publish_rate (and a 0 '
                                        'when switched off or shut down)'),
    'publish_markers': _switch('publish ~/markers (RViz) at about 10 Hz'),
    'door_open_time': _door_time(defaults.DOOR_OPEN_TIME, 'from fully closed to fully open'),
    'door_close_time': _door_time(defaults.DOOR_CLOSE_TIME,
                                  'from fully open to fully closed'),
    # The power door (lift_kinematics.car.door_motion): its panels move on Peters journeys.
    'door_width': Spec(
        type='double', default=0.0, unit='m', low=0.0, high=MAX_DOOR_WIDTH, applies=STARTUP,
        description="the door's clear opening: > 0, the door is a motion of its panels under "
        'the door limits and door_open_time / door_close_time are its duration (either '
        "left at its default or given as that duration to the ns, else the node refuses to "
        'start); 0: the timed door'),
    'door_type': Spec(
        type='string', default='center', check=check_door_type, applies=STARTUP,
        description="'center': two panels, each travels door_width / 2 (joints "
        "lift_car_door_left, lift_car_door_right); 'side': one panel (lift_car_door)"),
    'door_max_velocity': _door_limit(DOOR_MAX_VELOCITY, 'velocity', 'm/s', 10.0),
    'door_max_acceleration': _door_limit(DOOR_MAX_ACCELERATION, 'acceleration', 'm/s^2',
                                         10.0),
    'door_max_jerk': _door_limit(DOOR_MAX_JERK, 'jerk', 'm/s^3', 100.0),
    'rmf_lift_name': Spec(
        type='string', default='', applies=STARTUP,
        description="the lift's name for Open-RMF: serve /lift_requests and publish "
        "/lift_states ('': off; needs rmf_lift_msgs)"),
    'measured_joint_states': Spec(
        type='string', default='', applies=STARTUP,
        description="sensor_msgs/JointState topic of the measured car (joint_name); '': off, "
        'the node is open-loop; never its own ~/joint_states'),
    'max_tracking_error': _threshold(
        0.02, 'm', 10.0, '|measured - reference| above which the car is stopped (a fault); a '
        'velocity drive lags by about its speed loop time constant times the speed'),
    'levelling_tolerance': _threshold(
        0.01, 'm', 1.0, 'a goal succeeds once the measured car is this close to the floor'),
    'levelling_timeout': _threshold(
        1.0, 's', 600.0, 'time after the reference arrived for the car to level'),
    'measurement_timeout': _threshold(
        0.5, 's', 600.0, 'longest time without a measurement before it is a fault'),
    'door_lock_tolerance': Spec(
        type='double', default=DOOR_LOCK_TOLERANCE, unit='m', low=0.0, high=0.1,
        low_open=True, applies=STARTUP,
        description='with measured_joint_states and door_width > 0: the car starts a motion '
        'only while every measured door panel is this close to closed (the door lock)'),
    'discovery_wait': Spec(
        type='double', default=DISCOVERY_WAIT_S, unit='s', low=0.0, high=60.0,
        applies=STARTUP,
        description='wall time the node looks on the graph for another node of its full name '
        'before it serves, and refuses to start if it finds one (an RMF lift looks 1 s more, '
        'for a LiftState of its rmf_lift_name); 0: it does not look'),
}
