"""A power door's bag made in process: the car at rest while its center door opens.

No node is started. The stream is the car resting at 0 m, a tick every :data:`TICK_NS`; the
door opens at :data:`OPENING_NS` from closed by the panels' motion the node plans
(:func:`lift_kinematics.car.door_motion.plan_panels`, :data:`DOOR` limits, 0.2 m a panel);
``~/car_state`` says CLOSED at the first tick, OPENING at the door's start (with the panels'
state and the door fields) and OPEN at its end; each tick's ``~/velocity_command`` is
[car, left panel, right panel] velocity (m/s) at the tick's stamp. Log times: each set-point
:data:`DELIVERY_NS` after its tick, its command :data:`TAKE_NS` after the set-point, unless a
burst holds commands back (:func:`power_door_records`).
"""

from lift_kinematics.car.door_motion import plan_panels
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics.plan.move import MotionState
from lift_kinematics.ros import topics
import numpy as np
from support.bag_records import Record, STORE, time_msg

NODE = topics.DEFAULT_NODE
TICK_NS = 10_000_000  # a 100 Hz stream
START_NS = 1_800_000_000 * 1_000_000_000
TICKS = 150
OPENING_NS = START_NS + 40 * TICK_NS + 3_000_000  # the door's start, between two ticks
DOOR = LiftLimits(max_velocity=0.5, max_acceleration=1.0, max_jerk=10.0)
TRAVEL = 0.2  # m, each panel of a 0.4 m center door
DELIVERY_NS = 1_000_000
TAKE_NS = 200_000
LATE_NS = 6_000_000  # how late a late tick comes


def _header(stamp_ns):
    return STORE.types['std_msgs/msg/Header'](stamp=time_msg(stamp_ns), frame_id='shaft')


def _car_state(stamp_ns, door_state, panels):
    return STORE.types[topics.CAR_STATE_TYPE](
        header=_header(stamp_ns), current_floor='', destination_floor='',
        next_stoppable_floor='', motion_state=0, position=0.0, velocity=0.0,
        door_state=door_state, fault='', door_position=panels.position,
        door_velocity=panels.velocity, door_acceleration=panels.acceleration,
        door_travel=TRAVEL, door_max_velocity=DOOR.max_velocity,
        door_max_acceleration=DOOR.max_acceleration, door_max_jerk=DOOR.max_jerk)


def _panels(motion, stamp_ns):
    """Return the panels' MotionState at ``stamp_ns`` (closed before the door's start)."""
    if stamp_ns < OPENING_NS:
        return MotionState(0.0, 0.0, 0.0)
    t = min((stamp_ns - OPENING_NS) * 1e-9, motion.duration)
    return motion.state_at(t)


def opening_ticks():
    """Return the ticks (numbers) whose panels move: the door's start to its end."""
    motion = plan_panels(MotionState(0.0, 0.0, 0.0), TRAVEL, DOOR)
    stamps = START_NS + TICK_NS * np.arange(TICKS)
    return np.flatnonzero((stamps > OPENING_NS)
                          & (stamps < OPENING_NS + motion.duration * 1e9)).tolist()


def power_door_records(changed=None, burst=(), late=()):
    """Return the bag's records (:class:`~support.bag_records.Record`) in log-time order.

    :param changed: None, or (tick, m/s): that tick's left-panel command is off by that much
    :param burst: ticks whose commands the recorder holds back: each logged (in order) just
        after the set-point of the tick after the last of them, before that tick's command
    """
    types = STORE.types
    motion = plan_panels(MotionState(0.0, 0.0, 0.0), TRAVEL, DOOR)
    end_ns = OPENING_NS + round(motion.duration * 1e9)
    records = [Record(f'{NODE}/car_state', topics.CAR_STATE_TYPE, START_NS + DELIVERY_NS,
                      _car_state(START_NS, 0, MotionState(0.0, 0.0, 0.0))),
               Record(f'{NODE}/car_state', topics.CAR_STATE_TYPE, OPENING_NS + DELIVERY_NS,
                      _car_state(OPENING_NS, 1, MotionState(0.0, 0.0, 0.0))),
               Record(f'{NODE}/car_state', topics.CAR_STATE_TYPE, end_ns + DELIVERY_NS,
                      _car_state(end_ns, 2, MotionState(TRAVEL, 0.0, 0.0)))]
    held = sorted(burst)
    for tick in range(TICKS):
        stamp = START_NS + tick * TICK_NS + (tick in late) * LATE_NS
        logged = stamp + DELIVERY_NS
        records.append(Record(f'{NODE}/reference', topics.REFERENCE_TYPE, logged,
                              types[topics.REFERENCE_TYPE](
                                  header=_header(stamp), journey_id=0,
                                  time_from_start=time_msg(0, 'builtin_interfaces/msg/Duration'),
                                  jerk=0.0, acceleration=0.0, velocity=0.0, distance=0.0,
                                  position=0.0)))
        velocity = _panels(motion, stamp).velocity
        data = np.array([0.0, velocity, velocity], dtype=np.float64)
        if changed is not None and tick == changed[0]:
            data[1] += changed[1]
        if held and held[0] <= tick <= held[-1]:
            logged = START_NS + (held[-1] + 1) * TICK_NS + (held[-1] + 1 in late) * LATE_NS \
                + DELIVERY_NS + (tick - held[0] + 1)
        else:
            logged += TAKE_NS
        records.append(Record(f'{NODE}/velocity_command', topics.COMMAND_TYPE, logged,
                              types[topics.COMMAND_TYPE](
                                  layout=types['std_msgs/msg/MultiArrayLayout'](
                                      dim=[], data_offset=0), data=data)))
    return sorted(records, key=lambda r: r.log_ns)
