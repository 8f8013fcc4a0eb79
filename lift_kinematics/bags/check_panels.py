"""check-bag's power door check (issue 26): each door motion rebuilt, its panels checked.

A node with ``door_width`` > 0 says in every ``~/car_state`` its door's travel and limits
(``door_travel``, ``door_max_velocity``, ``_acceleration``, ``_jerk``), and at each door
transition, stamped with its exact instant, the panels' state then (``door_position``,
``door_velocity``, ``door_acceleration``). An OPENING or CLOSING transition (a car state
whose door_state differs from the one before it by stamp) is the announcement of the door
motion that starts at its stamp: rebuilt here by the car's own
:func:`lift_kinematics.car.door_motion.plan_panels` (``plan_journey`` of the travel from
rest, ``plan_move`` from a moving state) to travel 0 or ``door_travel``. Then

- each ``~/car_state``'s panel state is that motion's at its stamp (to the tolerance);
- each ``~/joint_states`` message names the car's joint then the door's (both panels of a
  center door, the one of a side door) and has each panel's travel and velocity of the
  rebuilt motion at its stamp (to the tolerance); the car's own column is checked with the
  rest of ``~/joint_states`` (:mod:`.check_outputs`), as if the door joints were not there;
- each door motion's ``~/joint_trajectory`` (the car held: every point's car velocity 0,
  some panel position not 0) has the rebuilt motion's knots; the car's trajectories (the
  door held closed) are checked as every trajectory is;
- each ``~/velocity_command`` message of one value a joint (the car's, then each
  panel's) is of one tick: the message is paired once, all its columns together, with its
  tick's set-point (:func:`check_commands`, by the rules of
  :func:`~lift_kinematics.bags.check_velocity.check_velocity_topic`), and there its car's
  value is the set-point's velocity and each panel's the rebuilt panels' velocity at the
  set-point's stamp (a lost tick's: each within its own column's velocity between the
  set-points around it); before the first door motion in the bag the panels rest closed;
- the car never moves while a panel is open by more than ``--door-lock-tolerance``
  (m; default :data:`~lift_kinematics.car.door_motion.DOOR_LOCK_TOLERANCE`, 5 mm): no
  ``~/reference`` set-point has a velocity or acceleration while the rebuilt panels are
  beyond it.

A bag whose car states say no door travel (the timed door, or an older node) passes; the
report says that there was no power door.
"""

from types import SimpleNamespace

import numpy as np

from lift_kinematics.bags.check_outputs import command_values
from lift_kinematics.bags.check_velocity import check_velocity_topic, Column, set_point_column
from lift_kinematics.bags.read import num, out_of_tolerance, time_ns
from lift_kinematics.bags.reference import Hold
from lift_kinematics.car.door import CLOSING, OPENING
from lift_kinematics.car.door_motion import (
    DOOR_JOINTS, DOOR_LOCK_TOLERANCE, DOOR_TYPES, journey_ns, plan_panels)
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.plan.move import MotionState

_MOVING = {1: OPENING, 3: CLOSING}  # CarState's DOOR_OPENING, DOOR_CLOSING codes


class DoorMotions:
    """The door motions of one node's bag, rebuilt from its car states' announcements."""

    def __init__(self, states):
        """Rebuild every door motion from ``states`` (the node's ~/car_state messages)."""
        self.travel = float(states[-1].door_travel)
        last = states[-1]
        self.limits = LiftLimits(last.door_max_velocity, last.door_max_acceleration,
                                 last.door_max_jerk)
        # {start ns: (motion or None, end travel m)}; a later announcement at one stamp wins.
        starts, before = {}, None
        for message in sorted(states, key=lambda m: time_ns(m.header.stamp)):
            said, before = before, message.door_state
            if message.door_state in _MOVING and message.door_state != said:
                end = self.travel if message.door_state == 1 else 0.0
                start = MotionState(message.door_position, message.door_velocity,
                                    message.door_acceleration)
                starts[time_ns(message.header.stamp)] = (
                    plan_panels(start, end, self.limits), end)
        self.starts = np.array(sorted(starts), dtype=np.int64)
        self.motions = [starts[s][0] for s in sorted(starts)]
        self._ends = [starts[s][1] for s in sorted(starts)]

    def panel(self, stamp_ns):
        """Return the panels' (travel m, velocity m/s) at ``stamp_ns``; None before any motion."""
        state = self.state(stamp_ns)
        return None if state is None else (state.position, state.velocity)

    def state(self, stamp_ns):
        """Return the panels' MotionState (travel m) at ``stamp_ns``; None before any motion."""
        k = int(np.searchsorted(self.starts, stamp_ns, side='right')) - 1
        if k < 0:
            return None
        motion, t = self.motions[k], (stamp_ns - int(self.starts[k])) / 1e9
        if motion is None or stamp_ns - int(self.starts[k]) >= journey_ns(motion.duration):
            return MotionState(self._ends[k], 0.0, 0.0)
        return motion.state_at(t)

    def velocity_span(self, t0_ns, t1_ns):
        """Return (lowest, highest) of the panels' velocity (m/s) over [t0_ns, t1_ns] (ns).

        Each door motion's own span while it runs (a
        :class:`~lift_kinematics.bags.reference.Hold`), 0 where the panels rest.
        """
        first = int(np.searchsorted(self.starts, t0_ns, side='right')) - 1
        last = int(np.searchsorted(self.starts, t1_ns, side='right')) - 1
        spans = []
        for k in range(first, last + 1):
            a = t0_ns if k == first else int(self.starts[k])
            b = t1_ns if k == last else int(self.starts[k + 1])
            motion = self.motions[k] if k >= 0 else None
            end = a - 1 if motion is None else min(
                b, int(self.starts[k]) + journey_ns(motion.duration) - 1)
            if a <= end:
                spans.append(Hold(motion, int(self.starts[k])).span(a, end, 'velocity'))
            if end < b:
                spans.append((0.0, 0.0))  # at rest from its end on
        return min(low for low, _ in spans), max(high for _, high in spans)


def _door_joints(names, joint_name):
    """Return the door joints ``names`` (a list) has after the car's joint, or None."""
    for joints in DOOR_JOINTS.values():
        if names == [joint_name, *joints]:
            return joints
    return None


def power_door(topics):
    """Return whether the node of ``topics`` has a power door (door_travel in ~/car_state)."""
    states = topics['car_state'].messages if 'car_state' in topics else []
    return bool(states) and all(getattr(m, 'door_travel', 0.0) > 0.0 for m in states)


def car_only(topics, joint_name):
    """Return ``topics`` with ~/joint_states cut to the car's joint and without door motions.

    For :func:`.check_outputs.check_outputs`: a power door's joint states carry its joints
    after the car's, and its door motions' trajectories hold the car; both are checked here.
    Messages naming no door joints are kept as they are (and checked there).
    """
    cut = dict(topics)
    if 'joint_states' in topics:
        topic = topics['joint_states']
        messages = [SimpleNamespace(header=m.header, name=[joint_name],
                                    position=m.position[:1], velocity=m.velocity[:1])
                    if _door_joints(list(m.name), joint_name) else m for m in topic.messages]
        cut['joint_states'] = _view(topic, messages, range(len(messages)))
    if 'joint_trajectory' in topics:
        topic = topics['joint_trajectory']
        keep = [k for k, m in enumerate(topic.messages) if not _is_door_motion(m, joint_name)]
        messages = [_car_trajectory(topic.messages[k], joint_name) for k in keep]
        cut['joint_trajectory'] = _view(topic, messages, keep)
    return cut


def _view(topic, messages, indices):
    """Return a Topic-like view of ``topic`` holding ``messages`` (of ``indices``)."""
    return SimpleNamespace(name=topic.name, connection=topic.connection, read=topic.read,
                           messages=messages, log_ns=[topic.log_ns[k] for k in indices])


def _is_door_motion(message, joint_name):
    """Return whether a JointTrajectory is a door motion: door joints, the car held."""
    return _door_joints(list(message.joint_names), joint_name) is not None and all(
        point.velocities[0] == 0.0 for point in message.points) and any(
        any(point.positions[1:]) for point in message.points)


def _car_trajectory(message, joint_name):
    """Return a car motion's JointTrajectory cut to the car's joint (door joints: held)."""
    if _door_joints(list(message.joint_names), joint_name) is None:
        return message
    points = [SimpleNamespace(positions=p.positions[:1], velocities=p.velocities[:1],
                              accelerations=p.accelerations[:1],
                              time_from_start=p.time_from_start) for p in message.points]
    return SimpleNamespace(header=message.header, joint_names=[joint_name], points=points)


def check_panels(stream, topics, options, report, restarts=()):
    """Check a power door's motions against their closed form (module docstring).

    :param stream: the node's set-points (bag_check's stream of ~/reference), or None
    :param topics: the node's topics in the bag, {kind: bag_read Topic}
    :param options: check-bag's options (``tolerance``, ``joint_name``,
        ``door_lock_tolerance``)
    :param restarts: the index of the first set-point of each restarted run of the node
    """
    if not power_door(topics):
        report.info('  no power door (no door_travel in ~/car_state): panels not checked')
        return
    states = topics['car_state'].messages
    door = DoorMotions(states)
    tolerance = options.tolerance
    problems, worst = [], 0.0
    for k, message in enumerate(states):
        want = door.panel(time_ns(message.header.stamp))
        if want is None:
            continue
        error = max(abs(message.door_position - want[0]), abs(message.door_velocity - want[1]))
        worst = max(worst, error)
        if out_of_tolerance(error, tolerance):
            problems.append(f'car state #{k} (stamp {time_ns(message.header.stamp)} ns): '
                            f'panel {num(message.door_position)} m, '
                            f'{num(message.door_velocity)} m/s; the door motion\'s '
                            f'{num(want[0])} m, {num(want[1])} m/s')
    checked = _check_joint_states(door, topics.get('joint_states'), options.joint_name,
                                  tolerance, problems)
    trajectories = _check_trajectories(door, topics.get('joint_trajectory'),
                                       options.joint_name, tolerance, problems)
    moved = _car_moved_open(door, stream, getattr(options, 'door_lock_tolerance',
                                                  DOOR_LOCK_TOLERANCE))
    report.info(f'  power door: {len(door.motions)} door motions rebuilt (travel '
                f'{num(door.travel)} m); {checked} joint states and {trajectories} door '
                f'trajectories checked against them; max |car state panel error| '
                f'{worst:.3g}')
    if problems:
        report.fail_each('door panels that differ from their rebuilt door motion', problems)
    if moved:
        report.fail_each('~/reference set-points that move while a door panel is open by '
                         'more than the door lock tolerance', moved)


def _check_joint_states(door, topic, joint_name, tolerance, problems):
    """Check each joint state's door columns; return how many were checked."""
    checked = 0
    for k, message in enumerate(topic.messages if topic is not None else ()):
        joints = _door_joints(list(message.name), joint_name)
        want = door.panel(time_ns(message.header.stamp))
        if joints is None:
            problems.append(f'joint state #{k}: names {list(message.name)!r}, not the car\'s '
                            'joint then the door\'s')
            continue
        if want is None:
            continue
        checked += 1
        for column in range(1, 1 + len(joints)):
            error = max(abs(message.position[column] - want[0]),
                        abs(message.velocity[column] - want[1]))
            if out_of_tolerance(error, tolerance) or message.position[column] < 0.0:
                problems.append(f'joint state #{k} {message.name[column]}: '
                                f'{num(message.position[column])} m, '
                                f'{num(message.velocity[column])} m/s; the door motion\'s '
                                f'{num(want[0])} m, {num(want[1])} m/s')
    return checked


def _check_trajectories(door, topic, joint_name, tolerance, problems):
    """Check each door motion's trajectory against its rebuilt motion's knots; count them."""
    checked = 0
    for k, message in enumerate(topic.messages if topic is not None else ()):
        if not _is_door_motion(message, joint_name):
            continue
        stamp = time_ns(message.header.stamp)
        index = np.flatnonzero(door.starts == stamp)
        if not index.size or door.motions[index[0]] is None:
            problems.append(f'door trajectory #{k}: stamp {stamp} ns starts no door motion')
            continue
        want = trajectory_knots(door.motions[index[0]])
        times = [time_ns(p.time_from_start) for p in message.points]
        have = np.array([[p.positions[c], p.velocities[c], p.accelerations[c]]
                         for p in message.points for c in range(1, len(p.positions))])
        expected = np.repeat(np.column_stack(
            (want.position, want.velocity, want.acceleration)), len(message.joint_names) - 1,
            axis=0)
        if times != want.time_ns.tolist() or have.shape != expected.shape or np.any(
                out_of_tolerance(have - expected, tolerance)):
            problems.append(f'door trajectory #{k} (stamp {stamp} ns): its points are not the '
                            'knots of its door motion')
            continue
        checked += 1
    return checked


def check_commands(stream, topics, restarts, references, tolerance, report):
    """Check ~/velocity_command: each message, all its columns, against its tick's set-point.

    A node sends one value a message, the car's velocity; a power door's node one a joint: the
    car's, then each panel's (the most common count of the bag's messages tells the door
    type). Each message is paired once, with all its columns
    (:func:`~lift_kinematics.bags.check_velocity.check_velocity_topic`): the car's against the
    set-point's velocity (reported as the topic), each panel's against the rebuilt panels'
    velocity and acceleration at the set-point's stamp (reported as the topic and the
    joint). A message with another number of values fails
    (:func:`~lift_kinematics.bags.check_outputs.command_values`), and so does its pairing.

    :param stream: the node's set-points (check.py's stream of ~/reference)
    :param references: the :class:`~lift_kinematics.bags.reference.RunReference` of each run
    :return: how many values the pairing found are of ticks whose set-point the bag lacks
    """
    topic = topics['velocity_command']
    columns = [set_point_column(stream, topic.name, references)]
    counts = [len(m.data) - 1 for m in topic.messages if len(m.data) - 1 in DOOR_TYPES.values()]
    if power_door(topics) and counts:
        panels = max(set(counts), key=counts.count)
        joints = next(joints for joints in DOOR_JOINTS.values() if len(joints) == panels)
        columns += _panel_columns(DoorMotions(topics['car_state'].messages), stream,
                                  topic.name, joints, len(references))
    return check_velocity_topic(stream, topic, command_values(topic, report, len(columns)),
                                restarts, columns, tolerance, report, final_zero=True)


def _panel_columns(door, stream, name, joints, runs):
    """Return the :class:`~lift_kinematics.bags.check_velocity.Column` of each door joint.

    The panels' velocity and acceleration at each set-point's stamp stand for the
    set-point's; a column is reported as ``name`` and the joint.
    """
    rest = MotionState(0.0, 0.0, 0.0)  # before the first door motion: closed
    states = [door.state(int(t)) or rest for t in stream.stamp_ns]
    velocity = np.array([s.velocity for s in states], dtype=np.float64)
    acceleration = np.array([s.acceleration for s in states], dtype=np.float64)
    reference = SimpleNamespace(
        motions={k: (int(start), motion) for k, (start, motion) in
                 enumerate(zip(door.starts, door.motions))},
        span=lambda t0_ns, t1_ns, quantity: door.velocity_span(t0_ns, t1_ns))
    return [Column(f'{name} {joint}', velocity, acceleration, [reference] * runs,
                   lambda i: f'{stream.where(i)}, stamp {int(stream.stamp_ns[i])} ns')
            for joint in joints]


def _car_moved_open(door, stream, lock_tolerance):
    """Return the set-points that move while the rebuilt panels are beyond the tolerance."""
    if stream is None:
        return []
    values = stream.values
    moving = np.flatnonzero((values['velocity'] != 0.0) | (values['acceleration'] != 0.0))
    found = []
    for i in moving:
        panel = door.panel(int(stream.stamp_ns[i]))
        if panel is not None and panel[0] > lock_tolerance:
            found.append(f'{stream.where(i)}: the panels {num(panel[0])} m open')
    return found
