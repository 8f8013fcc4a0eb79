"""ROS 2 node ``lift_sim_node``: the car of ``urdf/lift_car.urdf`` in MuJoCo, owning ``/clock``.

The physics and the drive are :class:`lift_kinematics.sim.car.SimCar`; this node feeds it the
lift node's commands, paces it against the wall clock and publishes what it measures. It does
not use sim time itself (it refuses ``use_sim_time: true``): every other node does.

Interface
    ``lift_kinematics/joint_trajectory`` (trajectory_msgs/JointTrajectory), command
    ``trajectory``; or ``lift_kinematics/velocity_command`` (std_msgs/Float64MultiArray, one
    value), command ``velocity``
        The lift node's outputs (relative names: ``/lift_kinematics/...`` for a simulator in
        the root namespace, the lift node's in a namespace the two share; remap them for
        another node name). A trajectory needs the joint's positions, velocities and
        accelerations, the first point at time_from_start 0; a zero stamp means now; one
        that ended before now is refused (a warning), as joint_trajectory_controller does.
        A velocity command is held until the next one. With door panels in the URDF
        (:mod:`lift_kinematics.sim.car`), a trajectory's door joints drive them (a
        trajectory without them holds them closed), and a velocity command of one value
        per joint (the car's, then each door joint's, as ``joint_states`` orders them)
        drives them too (one value: the car only, the panels hold their commands).
    ``/clock`` (rosgraph_msgs/Clock)
        The simulation time, every 1/``clock_rate`` of it, and whenever lockstep pauses.
    ``joint_states`` (sensor_msgs/JointState)
        The measured joint (position, velocity, effort: the drive's force), then the URDF's
        door joints (each panel's travel from closed, its velocity, its motor's force),
        stamped with the simulation time, every 1/``joint_states_rate`` of it.
    ``~/imu`` (sensor_msgs/Imu)
        The accelerometer on the car floor (:mod:`lift_kinematics.sim.accelerometer`): the
        specific force (gravity included: +9.81 m/s^2 on z at rest) in the car's frame
        (``frame_id`` the car's link), stamped with the simulation time of each sample,
        every 1/``imu_rate`` of it; no orientation and no angular velocity (their
        covariances' first element -1, as sensor_msgs says), the acceleration's covariance
        the noise's variance on the diagonal (all 0, unknown, without noise). Published
        only while something subscribes (reliable, as joint_states).
    ``~/reset`` (std_srvs/Trigger)
        The car back at ``initial_position`` at rest, time 0, commands dropped (those held,
        and those sent before the reset that arrive after it). /clock = 0
        goes out at once (a lift node's clock jumps back there, and its stream's timer is due
        one period later, where a lockstep waiting for it may stand); joint_states go on from
        their first period after 0 (see :meth:`LiftSimNode._restart`).

Pacing and lockstep
    The simulation runs ``real_time_factor`` simulated seconds per wall second, or as fast as
    the machine allows when slower. Held back by up to :data:`MAX_LAG_S` of wall time, it
    catches up (it runs faster until it is on its pace again, never ahead of it); further
    behind, it goes on at its pace from where it is, the lost time not made up. With
    ``lockstep`` it also waits for the commands, so that a command's latency costs no
    simulated time and the results do not depend on the machine's load:

    - ``velocity``: each velocity command received lets it advance ``command_period`` (the
      lift node's 1/publish_rate: one command per tick of the lift node's stream). Until the
      first command after start or a reset it runs freely (the lift node's clock must run
      before it sends any).
    - ``trajectory``: it advances to the first /clock tick (so the lift node's clock runs),
      then waits; each trajectory lets it advance until one ``command_period`` after its
      end, rounded up to a /clock tick (the lift node's stream ticks once the motion ended).
      A motion therefore starts exactly at the simulation time the lift node stamped it.
      While the simulator waits the lift node's stream does not tick (its timer's first
      deadline is one period after the first /clock it sees); services and goals work, and
      the stream resumes with the next motion. Once the lift node's stream ticks, its
      velocity command (``lift_kinematics/velocity_command``, which it publishes in both
      modes) paces the simulation as in ``velocity`` mode, one ``command_period`` per
      command, from then on (after a reset it runs freely until the next that follows
      the lift node's re-home, see :meth:`LiftSimNode._since_reset`): a motion that
      replaces another mid-way (a re-target, a cancel, a stop) is then taken within a tick
      or two of its stamp whatever the machine's load, where the trajectories alone would
      let the simulation run on to the old motion's end, real_time_factor times the
      latency ahead of the lift node.

    The first tick that paces it (since the start or a reset) is logged at info level,
    "lockstep: paced by the lift node's ticks from t = ... s": the lift node's commands reach
    the simulator from then on (one sent before its subscription matched is lost, and until
    this line a simulator that runs freely follows none).

    While it waits, /clock and the latest joint_states are sent again every CLOCK_RESEND_S
    of wall time (rclpy's clock subscription and a lift node's measured states are best
    effort and may have joined late: a lift node waiting for its first measurement would
    otherwise wait for ever); their time does not change.

The wall clock
    With ``wall_clock`` the simulation's time is the system clock's (the ROS time of every
    node without sim time): its time 0 is the system clock at the start (and at each reset),
    it runs at real time and catches up when the machine held it back (never slower than
    the wall), its joint_states and ``~/imu`` are stamped on the system clock, a
    trajectory's stamp is read on it, and it publishes no /clock. For lift nodes on their
    own clock, as with a real drive: a simulator on another host whose link is cut then
    stops being heard while the lift node's time runs on (under sim time the lift node's
    clock would stop with it). Refused with ``lockstep`` or a ``real_time_factor`` other
    than 1.
"""

from dataclasses import replace
import math
import time

from lift_kinematics.car.parameters import PARAMETERS as LIFT_PARAMETERS
from lift_kinematics.car.schema import Spec, STARTUP
from lift_kinematics.ros.parameters import NodeParameters
from lift_kinematics.ros.qos import REFERENCE_QOS, TRAJECTORY_QOS
from lift_kinematics.ros.run import run_node, StartupRefused
from lift_kinematics.ros.share import share_directory
from lift_kinematics.sim.car import (
    COMMANDS, DEFAULT_IMU_RATE, DEFAULT_MACHINE_ROOM_HEIGHT, DEFAULT_PHYSICS_RATE,
    DEFAULT_ROPE_DAMPING, NS_PER_S, SimCar)
from lift_kinematics.ros.topics import DEFAULT_JOINT_NAME, DEFAULT_NODE
from lift_kinematics.plan.knots import Knots
import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

NODE_NAME = 'lift_sim'
SUMMARY = ('The lift car of urdf/lift_car.urdf in MuJoCo as a ROS 2 node: it follows the lift '
           "node's trajectory or velocity commands and publishes /clock and /joint_states.")
PACKAGE = 'lift_kinematics'
# The lift node's outputs, relative to the simulator's namespace (see the module docstring).
TRAJECTORY_TOPIC = f'{DEFAULT_NODE.lstrip("/")}/joint_trajectory'
VELOCITY_TOPIC = f'{DEFAULT_NODE.lstrip("/")}/velocity_command'
# /clock and joint_states: reliable and volatile as the lift node's stream (rclpy's time
# source reads /clock best effort, depth 1), depth 1000: at 10 times real time (1,000
# messages a wall second) a recorder that stalls for up to a second still gets every message
# (depth 100 lost some in a whole-suite run on the loaded 2-core machine).
CLOCK_QOS = JOINT_STATES_QOS = QoSProfile(
    depth=1000, reliability=REFERENCE_QOS.reliability, durability=REFERENCE_QOS.durability)
# Logged (info) at the first tick of the lift node that paces the simulation, since the start
# or a reset (see the module docstring): its commands reach the simulator from then on.
PACED_LINE = "lockstep: paced by the lift node's ticks"
# Wall seconds: how often a waiting simulator sends /clock and joint_states again, and the
# longest wait of the main loop (how late a SIGINT or SIGTERM may be acted on).
CLOCK_RESEND_S = 0.1
_POLL_S = 0.1
# Wall seconds the simulation may fall behind its pace before it gives up catching up (a
# slow machine: it runs as fast as it can instead of bursting).
MAX_LAG_S = 0.1
# Wall seconds the simulation may run between two looks at its commands (it takes one
# executor pass per batch, not per chunk: faster than real time that pass is most of the
# cost).
BATCH_S = 0.002


def default_urdf():
    """Return the installed urdf/lift_car.urdf of this package, or '' if it is not installed."""
    share = share_directory(PACKAGE)
    return str(share / 'urdf' / 'lift_car.urdf') if share is not None else ''


def _rate(default, description, low, high):
    """Return the row of a rate (Hz of simulated time)."""
    return Spec(type='double', default=default, unit='Hz', low=low, high=high,
                applies=STARTUP, description=description)


# The simulator's parameters, all read once, at start-up. The URDF's default is the installed
# one (found at start-up; '' if the package is not installed).
PARAMETERS = {
    'urdf': Spec(type='string', default='', applies=STARTUP,
                 description='path of the URDF to simulate (default: the installed '
                 'urdf/lift_car.urdf)'),
    'joint_name': Spec(type='string', default=DEFAULT_JOINT_NAME, applies=STARTUP,
                       description="the car's prismatic joint in the URDF"),
    'command': Spec(type='string', default='trajectory', applies=STARTUP,
                    description="how the drive is commanded: trajectory (the lift node's "
                    "~/joint_trajectory) or velocity (its ~/velocity_command)"),
    'physics_rate': _rate(DEFAULT_PHYSICS_RATE, 'physics steps per simulated second', 1.0,
                          100000.0),
    'clock_rate': _rate(100.0, "/clock messages per simulated second (at least the lift "
                        "node's publish_rate)", 1.0, 10000.0),
    'joint_states_rate': _rate(100.0, 'joint_states messages per simulated second', 1.0,
                               10000.0),
    'real_time_factor': Spec(type='double', default=1.0, low=0.01, high=1000.0,
                             applies=STARTUP,
                             description='simulated seconds per wall second (at most)'),
    'lockstep': Spec(type='bool', default=False, applies=STARTUP,
                     description='wait for the commands (see the module docstring)'),
    'command_period': Spec(type='double', default=0.01, unit='s', low=1e-4, high=10.0,
                           applies=STARTUP,
                           description='lockstep: simulated time one velocity command lets '
                           'pass, and how long a trajectory is followed past its end'),
    'initial_position': Spec(type='double', default=0.0, unit='m', low=-1e6, high=1e6,
                             applies=STARTUP, description='joint position the car starts '
                             'and is reset at, at rest'),
    'force_limit': Spec(type='double', default=0.0, unit='N', low=0.0, high=1e9,
                        applies=STARTUP, description="the drive's largest force, gravity's "
                        "share included; 0: the joint's URDF effort"),
    'rope_stiffness': Spec(type='double', default=0.0, unit='N', low=0.0, high=1e12,
                           applies=STARTUP, description='E*A of the rope the car hangs on '
                           '(the stiffness of one metre of it: k = E*A / L for a rope of '
                           'length L); 0: no rope, the drive moves the car rigidly'),
    'rope_damping': Spec(type='double', default=DEFAULT_ROPE_DAMPING, low=0.0, high=1.0,
                         applies=STARTUP,
                         description='damping ratio of the car on its rope, at every rope '
                         'length (with a rope)'),
    'machine_room_height': Spec(type='double', default=DEFAULT_MACHINE_ROOM_HEIGHT, unit='m',
                                low=-1e6, high=1e6, applies=STARTUP,
                                description="the rope's upper end, the machine at the top of "
                                "the shaft, in the joint's coordinate (with a rope: above the "
                                "travel)"),
    'imu_rate': _rate(DEFAULT_IMU_RATE, '~/imu messages per simulated second, a whole number '
                      'of physics steps apart; 0: no accelerometer', 0.0, 100000.0),
    'imu_noise_density': Spec(type='double', default=0.0, unit='m/s^2/sqrt(Hz)', low=0.0,
                              high=10.0, applies=STARTUP,
                              description="the accelerometer's white noise on each axis "
                              "(standard deviation density * sqrt(imu_rate) a sample; fixed "
                              "seed)"),
    'wall_clock': Spec(type='bool', default=False, applies=STARTUP,
                       description='run on the system clock: real time, stamps on it, no '
                       '/clock (see the module docstring)'),
    'discovery_wait': LIFT_PARAMETERS['discovery_wait'],  # one simulator of a name too
}


class LiftSimNode(Node):
    """The simulator: a :class:`SimCar`, its command subscription, /clock and joint_states."""

    def __init__(self, **kwargs):
        """Declare the parameters, load the URDF into MuJoCo and create the interfaces.

        :raises rclpy.exceptions.ParameterException: if a parameter override is refused
        :raises StartupRefused: for a URDF, joint or mode the simulator cannot run
        """
        super().__init__(NODE_NAME, **kwargs)
        # Declared and checked (kept alive by its callbacks on this node: nothing applies a
        # change, every parameter is read-only).
        NodeParameters(self, {**PARAMETERS,
                              'urdf': replace(PARAMETERS['urdf'], default=default_urdf())})
        value = {name: self.get_parameter(name).value for name in PARAMETERS}
        if self.get_parameter('use_sim_time').value:
            raise StartupRefused('lift_sim_node publishes /clock and must not use sim time '
                                 '(use_sim_time: false)')
        if value['wall_clock'] and (value['lockstep'] or value['real_time_factor'] != 1.0):
            raise StartupRefused('wall_clock runs at real time: not with lockstep nor with '
                                 f'real_time_factor {value["real_time_factor"]:g} (give 1)')
        if value['command'] not in COMMANDS:
            raise StartupRefused(f'command must be one of {COMMANDS}, not {value["command"]!r}')
        if not value['urdf']:
            raise StartupRefused(f'{PACKAGE} is not installed under AMENT_PREFIX_PATH or this '
                                 'interpreter\'s prefix: give the parameter urdf')
        try:
            with open(value['urdf'], encoding='utf-8') as file:
                urdf_text = file.read()
            self.car = SimCar(urdf_text, value['joint_name'], value['command'],
                              value['physics_rate'], value['force_limit'] or None,
                              value['initial_position'],
                              rope_stiffness=value['rope_stiffness'],
                              rope_damping=value['rope_damping'],
                              machine_room_height=value['machine_room_height'],
                              imu_rate=value['imu_rate'],
                              imu_noise_density=value['imu_noise_density'])
        except (OSError, ValueError) as error:
            raise StartupRefused(f'cannot simulate {value["urdf"]}: {error}') from None
        self._joint_name = value['joint_name']
        self._rtf = value['real_time_factor']
        self._wall = value['wall_clock']
        self._lockstep = value['lockstep']
        self._clock_ns = round(NS_PER_S / value['clock_rate'])
        self._states_ns = round(NS_PER_S / value['joint_states_rate'])
        self._period_ns = round(value['command_period'] * NS_PER_S)
        self._clock_pub = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self._states_pub = self.create_publisher(JointState, 'joint_states', JOINT_STATES_QOS)
        joints = 1 + len(self.car.door_joints)
        self._state = JointState(name=[self._joint_name, *self.car.door_joints],
                                 position=[0.0] * joints, velocity=[0.0] * joints,
                                 effort=[0.0] * joints)
        self._imu_pub = self.create_publisher(Imu, '~/imu', JOINT_STATES_QOS)
        self._imu = self._imu_message()
        # Lockstep: the lift node's ticks (its velocity commands) pace the simulation; in
        # trajectory mode only once the first has come (see the module docstring).
        self._paced = False
        # Commands sent before this (wall ns: the start, then the last reset) are dropped: a
        # transient-local trajectory the lift node sent for an earlier simulator's run would
        # otherwise be replayed into this one as it matches.
        self._reset_wall_ns = time.time_ns()
        # Lockstep: the lift node has sent a trajectory since the last reset (its re-home
        # holding the car there): until then its ticks and velocity commands are dropped.
        self._rehomed = True
        if self.car.command == 'trajectory':
            subscription = self.create_subscription(
                JointTrajectory, TRAJECTORY_TOPIC, self._since_reset(self._on_trajectory),
                TRAJECTORY_QOS)
            if self._lockstep:
                self.create_subscription(Float64MultiArray, VELOCITY_TOPIC,
                                         self._since_reset(lambda _: self._on_tick()),
                                         REFERENCE_QOS)
        else:
            subscription = self.create_subscription(
                Float64MultiArray, VELOCITY_TOPIC, self._since_reset(self._on_velocity),
                REFERENCE_QOS)
            if self._lockstep:  # only to see the lift node re-home after a reset
                self.create_subscription(JointTrajectory, TRAJECTORY_TOPIC,
                                         self._since_reset(self._on_rehomed), TRAJECTORY_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._restart()
        car = self.car
        rope = car.rope
        # Said once the simulator may serve (lift_kinematics.ros.run.run_node).
        self.ready_line = (
            f'ready: {value["urdf"]}, joint {self._joint_name!r} ({car.mass:g} kg, travel '
            f'{car.lower:g} to {car.upper:g} m, force limit {car.force_limit:g} N), '
            f'{car.command} from {subscription.topic_name}, physics at '
            f'{NS_PER_S / car.step_ns:g} Hz, real_time_factor {self._rtf:g}'
            + (', lockstep' if self._lockstep else '')
            + (f', on a rope from {rope.machine_height:g} m ('
               f'{rope.natural_frequency(car.lower):.3g} Hz at {car.lower:g} m, '
               f'{rope.natural_frequency(car.upper):.3g} Hz at {car.upper:g} m)'
               if rope is not None else '')
            + (f', accelerometer at {car.imu.rate:g} Hz' if car.imu.every else ''))

    def _imu_message(self):
        """Return the Imu message the samples are written into (frame, covariances set)."""
        message = Imu()
        message.header.frame_id = self.car.car_link
        message.orientation_covariance[0] = -1.0  # not measured (sensor_msgs/Imu)
        message.angular_velocity_covariance[0] = -1.0
        variance = self.car.imu.sigma ** 2
        for axis in range(3):
            message.linear_acceleration_covariance[4 * axis] = variance
        return message

    # ------------------------------------------------------------- commands
    def _restart(self):
        """Start the schedule from the car's time 0: /clock and joint_states due a period on.

        No joint state is stamped 0: ROS reads a JointState stamped 0 as unstamped (a lift
        node takes it as measured now: after a reset, the car at its initial position at the
        node's time before the jump, a tracking error of the whole way back).
        """
        self._next_clock_ns, self._next_states_ns = self._clock_ns, self._states_ns
        self._state_sent = False  # a joint state went out since the start or the reset
        self._anchor = None  # (wall s, sim ns) the pace is measured from; None: from now
        # ns: the system clock at the car's time 0 (wall_clock), added to every stamp.
        self._epoch_ns = 0
        if self._wall:
            self._epoch_ns, self._anchor = time.time_ns(), (time.monotonic(), 0)
        self._resent_s = -math.inf  # when /clock was last sent again while waiting (wall s)
        # Lockstep: the simulation time it may advance to (ns); None: freely.
        if not self._lockstep or self.car.command == 'velocity' or self._paced:
            self._budget_ns = None  # freely until the lift node's next tick
        else:
            self._budget_ns = self._clock_ns

    def _since_reset(self, callback):
        """Return a subscription callback: ``callback(message)`` if sent since the last reset.

        A command the lift node sent before it saw a reset (in flight as the reset was
        served) belongs to the old run: a velocity command applied would move the car from
        its initial position (seen: 1.6 mm, then a tracking fault), and a tick would let the
        new run stand one period on, where the lift node's timer, which skips its first tick
        after its clock went back (rcl: one period after the time it jumped to), may never
        tick: the two waited for each other. The publisher's source timestamp (the wall
        clock of this machine) tells them, for those in flight; those the lift node sends
        after the reset but before it saw it (answering an old /clock) are told by its
        re-home: in lockstep its ticks and velocity commands are dropped until a trajectory
        has come since the reset (the lift node, following the measured car, re-homes after
        a reset and sends one holding the car there).
        """
        def take(message, info):
            if info['source_timestamp'] >= self._reset_wall_ns:
                callback(message)
        return take

    def _on_rehomed(self, message):
        """Lockstep: a trajectory since the reset: the lift node has seen it and re-homed."""
        self._rehomed = True

    def _on_trajectory(self, message):
        """Follow a JointTrajectory (replacing what it starts before); warn if unusable."""
        self._on_rehomed(message)
        try:
            knots = self._knots(message)
            doors = {name: self._knots(message, name) for name in self.car.door_joints
                     if name in message.joint_names}
            start_ns = message.header.stamp.sec * NS_PER_S + message.header.stamp.nanosec
            start_ns = start_ns and start_ns - self._epoch_ns  # 0: now
            end_ns = self.car.set_trajectory(knots, start_ns, doors)
        except ValueError as error:
            self.get_logger().warning(f'trajectory refused: {error}')
            return
        if self._lockstep and not self._paced:
            grid = self._clock_ns
            wanted = -(-(end_ns + self._period_ns) // grid) * grid  # up to a /clock tick
            self._budget_ns = max(self._budget_ns, wanted)

    def _knots(self, message, joint=None):
        """Return the Knots of ``joint`` (None: this node's) in ``message`` (else ValueError)."""
        joint = self._joint_name if joint is None else joint
        if joint not in message.joint_names:
            raise ValueError(f'no joint {joint!r} in {list(message.joint_names)}')
        j = list(message.joint_names).index(joint)
        n = len(message.joint_names)
        points = message.points
        if any(len(point.positions) != n or len(point.velocities) != n
               or len(point.accelerations) != n for point in points):
            raise ValueError('every point needs positions, velocities and accelerations of '
                             'every joint (quintic splines)')
        return Knots(
            np.array([p.time_from_start.sec * NS_PER_S + p.time_from_start.nanosec
                      for p in points], dtype=np.int64),
            np.array([p.positions[j] for p in points]),
            np.array([p.velocities[j] for p in points]),
            np.array([p.accelerations[j] for p in points]))

    def _on_velocity(self, message):
        """Hold a velocity command; in lockstep, let the simulation advance one period."""
        if self._lockstep:
            if not self._rehomed:
                return
            self._on_tick()
        joints = len(self._state.name)
        if len(message.data) not in (1, joints):
            self.get_logger().warning(
                f'velocity command refused: {len(message.data)} values for {joints} joints '
                '(give 1, the car, or one a joint)')
            return
        try:
            self.car.set_velocity(message.data[0], message.data[1:])
        except ValueError as error:
            self.get_logger().warning(f'velocity command refused: {error}')

    def _on_tick(self):
        """Lockstep: a tick of the lift node lets the simulation advance one command period.

        The first (since the start or a reset) counts from the car's time now, and is logged
        (PACED_LINE): from then on the simulator takes the lift node's commands.
        """
        if not self._rehomed:
            return
        first = self._budget_ns is None or not self._paced
        if first:
            self.get_logger().info(f'{PACED_LINE} from t = {self.car.time_ns / NS_PER_S:.3f} s')
        self._paced = True
        self._budget_ns = (self.car.time_ns if first else self._budget_ns) + self._period_ns

    def _on_reset(self, request, response):
        """Reset the car and the time (a simulator reset)."""
        self.car.reset()
        self._reset_wall_ns = time.time_ns()
        self._rehomed = not self._lockstep
        self._restart()
        self._publish_clock()
        response.success = True
        response.message = (f'car at rest at {self.car.initial_position!r} m, time 0, '
                            'commands dropped')
        return response

    # ------------------------------------------------------------ simulation
    def publish_due(self, clock=False):
        """Publish /clock (also if ``clock``) and joint_states if due at the car's time."""
        now_ns = self.car.time_ns
        if clock or now_ns >= self._next_clock_ns:
            self._publish_clock()
            self._next_clock_ns = (now_ns // self._clock_ns + 1) * self._clock_ns
        if now_ns >= self._next_states_ns:
            state = self._state
            state.header.stamp.sec, state.header.stamp.nanosec = divmod(
                now_ns + self._epoch_ns, NS_PER_S)
            car = self.car
            state.position = [car.position, *car.door_positions]
            state.velocity = [car.velocity, *car.door_velocities]
            state.effort = [car.effort, *car.door_efforts]
            self._states_pub.publish(state)
            self._state_sent = True
            self._next_states_ns = (now_ns // self._states_ns + 1) * self._states_ns
        self._publish_imu()

    def _publish_imu(self):
        """Publish the accelerometer's samples since the last call (if anyone subscribes)."""
        times, values = self.car.take_imu()
        if not times.size or not self._imu_pub.get_subscription_count():
            return
        message = self._imu
        stamp, acceleration = message.header.stamp, message.linear_acceleration
        for t_ns, (x, y, z) in zip(times.tolist(), values.tolist()):
            stamp.sec, stamp.nanosec = divmod(t_ns + self._epoch_ns, NS_PER_S)
            acceleration.x, acceleration.y, acceleration.z = x, y, z
            self._imu_pub.publish(message)

    def _publish_clock(self):
        """Publish /clock = the car's time (none on the wall clock)."""
        if self._wall:
            return
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(self.car.time_ns, NS_PER_S)
        self._clock_pub.publish(message)

    def run_due(self):
        """Advance the physics while its time has come; return how long to wait (s).

        Chunk by chunk (up to the next /clock or joint_states, or where lockstep stops), for
        at most BATCH_S of wall time, so the caller takes the commands between batches.
        """
        started = time.monotonic()
        while True:
            wait_s = self._run_chunk()
            if wait_s > 0.0 or time.monotonic() - started >= BATCH_S:
                return wait_s

    def _run_chunk(self):
        """Advance the physics to the next output if its time has come; return the wait (s)."""
        car = self.car
        now_ns = car.time_ns
        wall = time.monotonic()
        target_ns = min(self._next_clock_ns, self._next_states_ns)
        if self._budget_ns is not None:
            if self._budget_ns <= now_ns:  # waiting for commands
                self._anchor = None
                if wall - self._resent_s >= CLOCK_RESEND_S:
                    self._publish_clock()
                    if self._state_sent:
                        self._states_pub.publish(self._state)
                    self._resent_s = wall
                return min(CLOCK_RESEND_S, _POLL_S)
            target_ns = min(target_ns, self._budget_ns)
        if self._anchor is None:
            self._anchor = (wall, now_ns)
        wall_0, sim_0 = self._anchor
        due = wall_0 + (target_ns - sim_0) / (self._rtf * NS_PER_S)
        if wall < due:
            return min(due - wall, _POLL_S)
        car.advance(-(-(target_ns - now_ns) // car.step_ns))
        # Where lockstep stops, /clock goes out: the lift node must see the time it waits at.
        self.publish_due(clock=self._budget_ns is not None and car.time_ns >= self._budget_ns)
        if wall - due > MAX_LAG_S and not self._wall:
            self._anchor = None  # too far behind: run as fast as possible from here
        return 0.0


def _serve(node, executor, running):
    """Step the simulation between bounded spins of ``node`` while ``running()``; return 0."""
    wait_s = 0.0
    while running():
        executor.spin_once(timeout_sec=wait_s)
        wait_s = node.run_due()
    return 0


def main(args=None):
    """Run the simulator until SIGINT or SIGTERM (:func:`lift_kinematics.ros.run.run_node`).

    :return: exit status: 0 after a signal, 1 if it cannot start with its parameters, 2 for
        bad ROS arguments
    """
    return run_node('lift_sim_node', NODE_NAME, LiftSimNode, SingleThreadedExecutor, _serve,
                    args, parameters=PARAMETERS, summary=SUMMARY,
                    described_in='docs/ros2_control.md#the-mujoco-car-lift_sim_node')
