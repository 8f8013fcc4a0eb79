"""The node's outputs for simulators, ros2_control and RViz: standard messages, no math.

:class:`StandardOutputs` owns four publishers of a node (all private names, remappable):

``~/joint_trajectory`` (trajectory_msgs/JointTrajectory, reliable, transient local, depth 1)
    One message per motion that starts: ``header.stamp`` = its start on the node clock, the
    knots of :func:`lift_kinematics.plan.knots.trajectory_knots` as points (P, V, A, so
    joint_trajectory_controller's quintic splines follow the closed form). Depth 1: a
    controller that starts late gets the latest motion, not older ones it would reject as
    ended. A motion of no duration (d = 0) sends none (its one point would end in the past).
    With a power door (``door_width`` > 0) every message names the car's joint and the
    door's (``lift_car_door_left``, ``lift_car_door_right``; ``lift_car_door``): a car motion
    holds the door joints closed, and each door motion (at the tick after it starts, stamped
    with its start) is its panels' knots, the car held at rest.
``~/joint_states`` (sensor_msgs/JointState)
    The reference car's position and velocity at every stream tick, stamped with the tick;
    with a power door, each panel's travel from closed (m, >= 0) and velocity too.
``~/velocity_command`` (std_msgs/Float64MultiArray, one element a joint)
    The reference velocity at every tick, for forward_command_controller /
    JointGroupVelocityController ``~/commands``; with a power door each panel's velocity
    after it, in ``~/joint_states``' order (lift_sim_node drives its panels with them).
    They hold the last command, so zeros are sent when the output is switched off and when
    the node shuts down.
``~/markers`` (visualization_msgs/MarkerArray, at most every MARKER_PERIOD_S of node time)
    The car at its reference position, coloured and labelled by its motion state, and its
    door on the car's front, coloured by the door's state (which the label says too): the
    timed door one panel as wide as the door is shut; a power door its panels where they
    are (:func:`place_panels`: a center door two, a side door one, each door_width / panels
    wide, slid its travel from closed), each time; the shaft and a labelled line at each
    floor (parameter ``floor_heights``, if the node has it) when they change and every
    STATIC_PERIOD_S.

Each output is switched by a bool parameter (``publish_joint_trajectory`` ...), kept here and
changed by :meth:`StandardOutputs.apply` (the node hands it every change of its parameters
that the outputs apply), so a tick reads no parameter. The joint is parameter ``joint_name``.
"""

from builtin_interfaces.msg import Duration as DurationMsg
from geometry_msgs.msg import Point
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.ros.qos import NO_PUBLISHER_EVENTS, TRAJECTORY_QOS
from rclpy.duration import Duration
from rclpy.exceptions import ParameterNotDeclaredException, ParameterUninitializedException
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

NS_PER_S = 1_000_000_000
# Switch parameter of each output, by topic.
SWITCHES = {
    'joint_trajectory': 'publish_joint_trajectory',
    'joint_states': 'publish_joint_states',
    'velocity_command': 'publish_velocity_command',
    'markers': 'publish_markers',
}
MARKER_PERIOD_S = 0.1  # markers at about 10 Hz of node time
STATIC_PERIOD_S = 1.0  # shaft and floor markers again at least this often (s of node time)
# How long shutdown waits for subscribers to acknowledge the final zero command (s).
ZERO_COMMAND_ACK_TIMEOUT_S = 1.0

# Marker geometry (m): the car is a box whose floor is at the reference position.
CAR_SIZE = (1.6, 1.4, 2.3)
SHAFT_MARGIN = 0.5
# Colours (r, g, b, a) of the car by motion state, and of shaft and floors.
COLOURS = {
    'at rest': (0.2, 0.7, 0.3, 1.0), 'up': (0.2, 0.4, 0.9, 1.0),
    'down': (0.9, 0.5, 0.1, 1.0), 'shaft': (0.6, 0.6, 0.6, 0.25), 'floor': (0.9, 0.9, 0.9, 1.0),
}
# The door panel (m): across the car's front face (y = -CAR_SIZE[1] / 2), fully shut this wide
# and high, narrowing as it opens; coloured by the door's state.
DOOR_SIZE = (1.1, 0.05, 2.1)
DOOR_COLOURS = {
    CLOSED: (0.3, 0.3, 0.35, 1.0), OPENING: (1.0, 0.8, 0.0, 1.0), OPEN: (0.9, 0.1, 0.1, 1.0),
    CLOSING: (1.0, 0.8, 0.0, 1.0),
}


def duration_msg(nanoseconds):
    """Return a builtin_interfaces Duration of a whole number of ns (>= 0)."""
    sec, nanosec = divmod(int(nanoseconds), NS_PER_S)
    return DurationMsg(sec=sec, nanosec=nanosec)


def joint_trajectory(knots, joint_name, stamp, frame_id, door_joints=(), held=None):
    """Return the JointTrajectory of ``knots`` (:class:`~lift_kinematics.plan.knots.Knots`).

    :param stamp: builtin_interfaces Time of the motion's start
    :param door_joints: a power door's joints (none for the timed door): each message names
        the car's joint and every door joint, so a controller of them all takes each
    :param held: None: ``knots`` are the car's, the door joints held closed (0); a position
        (m): ``knots`` are each door panel's, the car held at rest there
    """
    message = JointTrajectory(joint_names=[joint_name, *door_joints])
    message.header.stamp = stamp
    message.header.frame_id = frame_id
    panels = len(door_joints)
    points = zip(knots.time_ns.tolist(), knots.position.tolist(), knots.velocity.tolist(),
                 knots.acceleration.tolist())
    if held is None:
        rows = (([p] + [0.0] * panels, [v] + [0.0] * panels, [a] + [0.0] * panels, t)
                for t, p, v, a in points)
    else:
        rows = (([held] + [p] * panels, [0.0] + [v] * panels, [0.0] + [a] * panels, t)
                for t, p, v, a in points)
    message.points = [
        JointTrajectoryPoint(positions=p, velocities=v, accelerations=a,
                             time_from_start=duration_msg(t)) for p, v, a, t in rows]
    return message


def motion_state(velocity):
    """Return 'up', 'down' or 'at rest' for a reference velocity (m/s)."""
    return 'up' if velocity > 0.0 else 'down' if velocity < 0.0 else 'at rest'


def _marker(namespace, marker_id, marker_type, colour, scale):
    """Return a Marker (ADD, identity orientation) with ``scale`` (x, y, z in m)."""
    marker = Marker(ns=namespace, id=marker_id, type=marker_type, action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.scale.x, marker.scale.y, marker.scale.z = scale
    marker.color = ColorRGBA(**dict(zip('rgba', colour)))
    return marker


def door_marker():
    """Return the door panel's Marker on the car's front face (placed by :func:`place_door`)."""
    marker = _marker('door', 0, Marker.CUBE, DOOR_COLOURS[CLOSED], DOOR_SIZE)
    marker.pose.position.y = -0.5 * CAR_SIZE[1]
    return marker


def place_door(marker, position, colour, fraction):
    """Place the door panel ``marker`` on the car at ``position`` (m), in place.

    :param colour: the ColorRGBA of the door's state (DOOR_COLOURS)
    :param fraction: how far open it is, 0.0 closed to 1.0 open: the panel is (1 - fraction)
        of DOOR_SIZE wide (a sliver when open, so RViz still draws it)
    """
    marker.pose.position.z = position + 0.5 * DOOR_SIZE[2]
    marker.scale.x = max(1.0 - fraction, 0.01) * DOOR_SIZE[0]
    marker.color = colour
    return marker


def panel_markers(door_joints, width):
    """Return a power door's panel Markers (ids 0, 1, ...), each ``width`` / panels wide."""
    panels = len(door_joints)
    size = (width / panels, DOOR_SIZE[1], DOOR_SIZE[2])
    markers = [_marker('door', index, Marker.CUBE, DOOR_COLOURS[CLOSED], size)
               for index in range(panels)]
    for marker in markers:
        marker.pose.position.y = -0.5 * CAR_SIZE[1]
    return markers


def place_panels(markers, position, colour, travel, width):
    """Place a power door's panel ``markers`` on the car at ``position`` (m), in place.

    Across the front face (x), as urdf/lift_car.urdf's joints: closed, the panels share the
    opening ``width`` (m: a center door's left one on -x, its right one on +x; a side
    door's one centred); each slides ``travel`` (m, its travel from closed) outwards, the
    left one towards -x, the others towards +x.
    """
    panels = len(markers)
    for index, marker in enumerate(markers):
        side = -1.0 if panels == 2 and index == 0 else 1.0
        closed = 0.0 if panels == 1 else side * 0.25 * width
        marker.pose.position.x = closed + side * travel
        marker.pose.position.z = position + 0.5 * DOOR_SIZE[2]
        marker.color = colour
    return markers


def floor_markers(floor_heights):
    """Return a line across the shaft and a text label for each floor height (m)."""
    half_x, half_y = 0.5 * CAR_SIZE[0] + SHAFT_MARGIN, 0.5 * CAR_SIZE[1] + SHAFT_MARGIN
    markers = []
    for index, height in enumerate(floor_heights):
        line = _marker('floors', index, Marker.LINE_STRIP, COLOURS['floor'], (0.03, 0.0, 0.0))
        line.points = [Point(x=x, y=y, z=float(height)) for x, y in (
            (-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y),
            (-half_x, -half_y))]
        label = _marker('floor_labels', index, Marker.TEXT_VIEW_FACING, COLOURS['floor'],
                        (0.0, 0.0, 0.3))
        label.pose.position.x, label.pose.position.z = half_x + 0.6, float(height) + 0.2
        label.text = f'floor {index}: {height:g} m'
        markers += [line, label]
    return markers


class StandardOutputs:
    """Publishers of the standard outputs of ``node`` and the messages they send."""

    def __init__(self, node, stream_qos, lock, door_joints=(), door_width=0.0):
        """Create the publishers (``stream_qos`` for the per-tick and marker topics).

        The node must have declared ``joint_name`` and the switch parameters, hand their
        changes to :meth:`apply`, and call :meth:`tick` holding ``lock`` (a threading.Lock),
        which :meth:`apply` takes too: a switched-off velocity command's final 0 cannot be
        overtaken by a tick. ``door_joints``: a power door's joints (door_width > 0), in
        ~/joint_states and ~/joint_trajectory after the car's; ``door_width`` (m) its clear
        opening, which its panel markers share.
        """
        self._node = node
        self._lock = lock
        quiet = {'event_callbacks': NO_PUBLISHER_EVENTS}  # see lift_kinematics.ros.qos
        self._trajectory_pub = node.create_publisher(
            JointTrajectory, '~/joint_trajectory', TRAJECTORY_QOS, **quiet)
        self._state_pub = node.create_publisher(JointState, '~/joint_states', stream_qos,
                                                **quiet)
        self._command_pub = node.create_publisher(
            Float64MultiArray, '~/velocity_command', stream_qos, **quiet)
        self._marker_pub = node.create_publisher(MarkerArray, '~/markers', stream_qos, **quiet)
        self._enabled = {name: node.get_parameter(name).value for name in SWITCHES.values()}
        self._joint_name = node.get_parameter('joint_name').value
        # The per-tick messages, kept and updated (publish serialises them at once).
        self._door_joints = tuple(door_joints)
        panels = len(self._door_joints)
        self._state = JointState(name=[self._joint_name, *self._door_joints],
                                 position=[0.0] * (1 + panels), velocity=[0.0] * (1 + panels))
        self._command = Float64MultiArray(data=[0.0] * (1 + panels))
        self._markers_ns = None  # stamp of the last markers sent, ns
        self._extent = None  # (lowest, highest) position the shaft marker spans, m
        # Kept and updated (see markers()): the car and its label, and the static markers.
        self._car = (_marker('car', 0, Marker.CUBE, COLOURS['at rest'], CAR_SIZE),
                     _marker('car_label', 0, Marker.TEXT_VIEW_FACING, COLOURS['at rest'],
                             (0.0, 0.0, 0.35)))
        self._door_width = door_width
        self._panels = panel_markers(self._door_joints, door_width) if self._door_joints \
            else [door_marker()]
        self._colours = {state: ColorRGBA(**dict(zip('rgba', COLOURS[state])))
                         for state in ('at rest', 'up', 'down')}
        self._door_colours = {state: ColorRGBA(**dict(zip('rgba', colour)))
                              for state, colour in DOOR_COLOURS.items()}
        self._static, self._static_key, self._static_ns = [], None, 0

    def apply(self, changes):
        """Take new switches and a new joint name (``{name: value}``).

        A velocity command switched off sends one 0 (a velocity controller holds the last).
        """
        with self._lock:
            for name, value in changes.items():
                if name in self._enabled:
                    was = self._enabled[name]
                    self._enabled[name] = value
                    if name == SWITCHES['velocity_command'] and was and not value:
                        self._command_pub.publish(self._zero_command())
                elif name == 'joint_name':
                    self._joint_name = value
                    self._state.name = [value, *self._door_joints]

    def motion_started(self, knots, stamp, frame_id):
        """Publish the JointTrajectory of a motion starting at ``stamp`` (Time message)."""
        self._widen(min(knots.position), max(knots.position))
        if self._enabled[SWITCHES['joint_trajectory']] and len(knots.time_ns) > 1:
            self._trajectory_pub.publish(
                joint_trajectory(knots, self._joint_name, stamp, frame_id, self._door_joints))

    def door_motion_started(self, knots, car_position, stamp, frame_id):
        """Publish the JointTrajectory of a power door's motion starting at ``stamp``.

        ``knots`` are each panel's; the car is held at ``car_position`` (m).
        """
        if self._enabled[SWITCHES['joint_trajectory']] and len(knots.time_ns) > 1:
            self._trajectory_pub.publish(joint_trajectory(
                knots, self._joint_name, stamp, frame_id, self._door_joints, car_position))

    def hold(self, position, frame_id):
        """Publish a one-point JointTrajectory holding the joint at ``position`` (m), now.

        Stamp 0 ("start now": a controller takes it on receipt; a stamped point at time 0
        would end in the past and be rejected), velocity and acceleration 0. A power door's
        joints are held where the last tick put them (a door motion the re-home starts is
        sent at the next tick, as every door motion).
        """
        if self._enabled[SWITCHES['joint_trajectory']]:
            rest = [0.0] * (1 + len(self._door_joints))
            message = JointTrajectory(joint_names=list(self._state.name), points=[
                JointTrajectoryPoint(positions=[position, *self._state.position[1:]],
                                     velocities=rest, accelerations=rest,
                                     time_from_start=duration_msg(0))])
            message.header.frame_id = frame_id
            self._trajectory_pub.publish(message)

    def tick(self, reference, door, panel=None):
        """Publish the per-tick outputs of a stream tick's LiftReference (header filled).

        :param door: returns the door's state and how far open it is (0.0 to 1.0) at the
            tick, called only when markers are due
        :param panel: returns a power door's panels' MotionState at the tick (travel from
            closed, m; m/s), called only with door joints
        """
        doors = range(1, 1 + len(self._door_joints))
        travel, speed = panel()[:2] if doors else (0.0, 0.0)
        if self._enabled[SWITCHES['joint_states']]:
            state = self._state
            state.header.stamp = reference.header.stamp
            state.position[0], state.velocity[0] = reference.position, reference.velocity
            for index in doors:
                state.position[index], state.velocity[index] = travel, speed
            self._state_pub.publish(state)
        if self._enabled[SWITCHES['velocity_command']]:
            command = self._command.data
            command[0] = reference.velocity
            for index in doors:
                command[index] = speed
            self._command_pub.publish(self._command)
        if self._enabled[SWITCHES['markers']]:
            stamp = reference.header.stamp
            now_ns = stamp.sec * NS_PER_S + stamp.nanosec
            last = self._markers_ns
            # Due, or the clock jumped back (a simulator restarted /clock).
            if last is None or not last <= now_ns < last + MARKER_PERIOD_S * NS_PER_S:
                self._markers_ns = now_ns
                self._marker_pub.publish(self.markers(reference, *door(), travel))

    def stop(self):
        """Send a zero velocity command (if that output is on) and wait for its acks."""
        if self._enabled[SWITCHES['velocity_command']]:
            self._command_pub.publish(self._zero_command())
            self._command_pub.wait_for_all_acked(Duration(seconds=ZERO_COMMAND_ACK_TIMEOUT_S))

    def _zero_command(self):
        """Return a velocity command of 0 for every joint (the car's, the door's)."""
        return Float64MultiArray(data=[0.0] * (1 + len(self._door_joints)))

    def _floor_heights(self):
        """Return the configured floor heights (m); none for a car without floors.

        An empty list leaves a parameter uninitialised in rclpy, so a car with no floors has
        ``floor_heights`` declared but no value.
        """
        try:
            return tuple(self._node.get_parameter('floor_heights').value)
        except (ParameterNotDeclaredException, ParameterUninitializedException):
            return ()

    def _widen(self, low, high):
        """Make the shaft marker span positions ``low`` .. ``high`` (m) too."""
        if self._extent is None:
            self._extent = (low, high)
        else:
            self._extent = (min(self._extent[0], low), max(self._extent[1], high))

    def markers(self, reference, door=CLOSED, fraction=0.0, travel=0.0):
        """Return the MarkerArray due at ``reference`` (its header's stamp and frame).

        ``door`` is the door's state and ``fraction`` how far open it is (0.0 to 1.0); with
        door joints, ``travel`` is each panel's travel from closed (m).
        The car, its label and its door every time; the shaft and floors when they changed (after a
        DELETEALL if the floors did) and every STATIC_PERIOD_S, for an RViz that starts late.
        Messages are kept and updated: building and serialising markers is the costly part.
        """
        floors = self._floor_heights()
        self._widen(min((reference.position, *floors)), max((reference.position, *floors)))
        stamp = reference.header.stamp
        now_ns = stamp.sec * NS_PER_S + stamp.nanosec
        state = motion_state(reference.velocity)
        car, label = self._car
        car.pose.position.z = reference.position + 0.5 * CAR_SIZE[2]
        label.pose.position.z = reference.position + CAR_SIZE[2] + 0.4
        car.color = label.color = self._colours[state]
        label.text = (f'journey {reference.journey_id}: {state}, '
                      f'{reference.position:.2f} m, {reference.velocity:+.2f} m/s, '
                      f'door {door}')
        colour = self._door_colours[door]
        if self._door_joints:
            place_panels(self._panels, reference.position, colour, travel, self._door_width)
        else:
            place_door(self._panels[0], reference.position, colour, fraction)
        markers = [car, label, *self._panels]
        key = (floors, self._extent, reference.header.frame_id)
        if key != self._static_key or not \
                self._static_ns <= now_ns < self._static_ns + STATIC_PERIOD_S * NS_PER_S:
            markers = self._static_markers(floors, key) + markers
            self._static_ns = now_ns
        for marker in markers:
            marker.header = reference.header
        return MarkerArray(markers=markers)

    def _static_markers(self, floors, key):
        """Return the shaft and floor markers (built anew when ``key`` changed)."""
        if key != self._static_key:
            low = self._extent[0] - SHAFT_MARGIN
            high = self._extent[1] + CAR_SIZE[2] + SHAFT_MARGIN
            shaft = _marker('shaft', 0, Marker.CUBE, COLOURS['shaft'], (
                CAR_SIZE[0] + 2 * SHAFT_MARGIN, CAR_SIZE[1] + 2 * SHAFT_MARGIN, high - low))
            shaft.pose.position.z = 0.5 * (low + high)
            # DELETEALL first when the floors changed: floors no longer configured go too.
            clear = ([Marker(action=Marker.DELETEALL)]
                     if self._static_key is None or key[0] != self._static_key[0] else [])
            self._static = clear + [shaft, *floor_markers(floors)]
            self._static_key = key
            return self._static
        return [m for m in self._static if m.action != Marker.DELETEALL]
