"""The car of a URDF in MuJoCo, with a drive that follows what ros2_control would send (no ROS).

:class:`SimCar` builds the MuJoCo model from the URDF text (``MjSpec``: the car's mass,
travel and rated force come from the file), adds one motor on the prismatic joint and steps
the physics at a fixed rate with gravity on and the implicitfast integrator. The drive has
one of two laws, chosen by ``command``, both here and nowhere else:

``trajectory`` (as joint_trajectory_controller with an effort interface)
    Follows the quintic splines through a trajectory's knots (position, velocity and
    acceleration: :func:`lift_kinematics.plan.knots.interpolate`); a new trajectory replaces
    the old one from its start time on. Force u = m (a_ref + g) + Kp e + Kd de/dt, with
    e = p_ref - p: feed-forward of the reference acceleration and of gravity, PD on the error.
``velocity`` (as JointGroupVelocityController with a velocity-controlled drive)
    Holds the last velocity command v_cmd. Force u = m g + Kv (v_cmd - v) + Ki * integral of
    (v_cmd - v) dt: feed-forward of gravity, PI on the velocity error (a plain P loop creeps
    under gravity at rest). The integral is kept as the commanded position (the integral of
    v_cmd) minus the car's position, so it does not drift with the step count.

Gains from one natural frequency w (rad/s) and critical damping: Kp = m w^2, Kd = 2 m w;
Kv = 2 m w, Ki = m w^2. The force is clamped to +-``force_limit`` (the joint's URDF
``effort`` unless overridden), so a drive too weak for m (g + a) cannot follow. Time is whole
ns, a multiple of the physics step.

With ``rope_stiffness`` > 0 the car hangs on a compliant rope
(:mod:`lift_kinematics.sim.rope`): the motor moves the sheave, not the car, and the same two
laws act on the sheave's coordinate s, aimed at sigma(p_ref) (where the sheave holds a car
hanging at p_ref) with the sheave's velocity slope sigma' v_ref; the feed-forward of the
trajectory law is (m + M) a_ref + m g (M: the sheave's mass) and the gains are those of the
sheave's stiff loops, w = :data:`~lift_kinematics.sim.rope.SHEAVE_NATURAL_FREQUENCY` on M.
The car follows through the rope, lagging by its stretch m a / k and ringing at its natural
frequency where the jerk steps; at rest it hangs level at the reference. The car's joint has
no travel limit then (a car ringing at an end floor would strike it: a real car has its
buffers beyond the end floors); its travel still bounds ``initial_position``. The measured
car (position, velocity) is the car's joint; the effort is the motor's force on the sheave.

The door panels (issue 26): each joint of the URDF named as a door joint
(:data:`~lift_kinematics.car.door_motion.DOOR_JOINT_NAMES`: ``lift_car_door_left`` /
``_right``, ``lift_car_door``) is a prismatic joint on the car, its position the panel's
travel from closed, with a motor of its own (bounded by its URDF ``effort``) and the car's
drive law on it, in the same mode and with the same natural frequency: trajectory, the
quintic through the door joint's knots of the same trajectory (a trajectory without them
holds the panels closed), with feed-forward m_p a_ref (m_p the panel's mass; gravity's
share along its axis, 0 for a horizontal panel); velocity, the door joint's velocity command
(:meth:`SimCar.set_velocity`'s ``doors``). The panels' masses are part of the car's
(:attr:`SimCar.mass` is the car body's subtree): the URDF takes them from the car body.

An accelerometer on the car floor (:mod:`lift_kinematics.sim.accelerometer`) samples the
specific force every 1/``imu_rate`` s; :meth:`SimCar.take_imu` returns what it took.
"""

import re

from lift_kinematics.car.door_motion import DOOR_JOINT_NAMES
from lift_kinematics.ros.topics import DEFAULT_JOINT_NAME
from lift_kinematics.plan.knots import interpolate, Knots
from lift_kinematics.sim.accelerometer import Accelerometer, add_accelerometer
from lift_kinematics.sim.accelerometer import DEFAULT_RATE as DEFAULT_IMU_RATE
from lift_kinematics.sim.rope import (
    add_sheave, DEFAULT_MACHINE_ROOM_HEIGHT, DEFAULT_ROPE_DAMPING, MAX_SHEAVE_STEP, Rope,
    SHEAVE_MASS, SHEAVE_NATURAL_FREQUENCY)
import mujoco
import numpy as np

COMMANDS = ('trajectory', 'velocity')
NS_PER_S = 1_000_000_000
DEFAULT_PHYSICS_RATE = 1000.0  # Hz
# rad/s: the drive's closed-loop natural frequency (critically damped); with 1 kHz steps it
# tracked the paper's 8 m journey to about 0.03 mm in trajectory mode.
DEFAULT_NATURAL_FREQUENCY = 30.0
ACTUATOR_NAME = 'lift_drive'
DOOR_ACTUATOR_SUFFIX = '_drive'  # a door joint's motor: lift_car_door_left_drive, ...
# Put before the URDF's links: MuJoCo's URDF import reads its compiler options at parse time
# (setting them on the spec afterwards does nothing). No visuals (a headless simulation), and
# the fixed shaft fused into the world body.
_COMPILER = '<mujoco><compiler discardvisual="true" fusestatic="true"/></mujoco>'


def _with_compiler_options(urdf_text):
    """Return ``urdf_text`` with the MuJoCo compiler element right after ``<robot ...>``."""
    text, count = re.subn(r'(<robot\b[^>]*>)', lambda m: m.group(1) + _COMPILER, urdf_text,
                          count=1)
    if not count:
        raise ValueError('the URDF has no <robot> element')
    return text


def check_knots(knots):
    """Raise ValueError unless ``knots`` is a trajectory the drive can follow.

    :param knots: :class:`~lift_kinematics.plan.knots.Knots`: at least one point, the first at
        time 0, times strictly increasing (whole ns), every value finite
    """
    time_ns = np.asarray(knots.time_ns)
    columns = [np.asarray(x, dtype=np.float64)
               for x in (knots.position, knots.velocity, knots.acceleration)]
    if time_ns.ndim != 1 or time_ns.size == 0 or any(x.shape != time_ns.shape for x in columns):
        raise ValueError('a trajectory needs >= 1 point, each with position, velocity and '
                         'acceleration')
    if time_ns[0] != 0:
        raise ValueError(f'the first point must be at time_from_start 0, not {time_ns[0]} ns')
    if np.any(np.diff(time_ns) <= 0):
        raise ValueError('time_from_start must increase strictly')
    if not all(np.all(np.isfinite(x)) for x in columns):
        raise ValueError('every position, velocity and acceleration must be finite')


class SimCar:
    """One car on a prismatic joint in MuJoCo, driven in ``trajectory`` or ``velocity`` mode.

    :param urdf_text: the URDF (text, not a path)
    :param joint_name: the car's prismatic joint
    :param command: 'trajectory' or 'velocity' (see the module docstring)
    :param physics_rate: steps per second of simulated time (Hz, > 0); the step is rounded to
        whole ns
    :param force_limit: the drive's largest force (N, > 0), gravity's share included; None:
        the joint's URDF ``effort``
    :param initial_position: joint position (m) the car starts and is reset at, at rest
    :param natural_frequency: w of the drive's loops (rad/s, > 0), without a rope
    :param rope_stiffness: E A of the rope (N, >= 0); 0: the car is rigidly driven
    :param rope_damping: damping ratio of the car on the rope (0 - 1)
    :param machine_room_height: the rope's upper end, H (m, above the travel)
    :param imu_rate: accelerometer samples per second (Hz, >= 0; 0: none), a whole number of
        physics steps apart
    :param imu_noise_density: the accelerometer's white noise (m/s^2/sqrt(Hz), >= 0)
    :raises ValueError: naming what is wrong (no such joint, not prismatic, a bad number, ...)
    """

    def __init__(self, urdf_text, joint_name=DEFAULT_JOINT_NAME, command='trajectory',
                 physics_rate=DEFAULT_PHYSICS_RATE, force_limit=None, initial_position=0.0,
                 natural_frequency=DEFAULT_NATURAL_FREQUENCY, rope_stiffness=0.0,
                 rope_damping=DEFAULT_ROPE_DAMPING,
                 machine_room_height=DEFAULT_MACHINE_ROOM_HEIGHT,
                 imu_rate=DEFAULT_IMU_RATE, imu_noise_density=0.0):
        """Build and compile the model, then put the car at rest at ``initial_position``."""
        if command not in COMMANDS:
            raise ValueError(f'command must be one of {COMMANDS}, not {command!r}')
        for name, value in (('physics_rate', physics_rate),
                            ('natural_frequency', natural_frequency)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a finite number > 0, not {value!r}')
        self.command = command
        self.step_ns = int(round(NS_PER_S / physics_rate))
        if self.step_ns < 1:
            raise ValueError(f'physics_rate {physics_rate!r} Hz is above 1 GHz')
        try:
            spec = mujoco.MjSpec.from_string(_with_compiler_options(urdf_text))
        except ValueError as error:
            raise ValueError(f'MuJoCo cannot load the URDF: {error}') from None
        joint = spec.joint(joint_name)
        if joint is None:
            raise ValueError(f'the URDF has no joint {joint_name!r} (it has '
                             f'{[j.name for j in spec.joints]})')
        if joint.type != mujoco.mjtJoint.mjJNT_SLIDE:
            raise ValueError(f'joint {joint_name!r} is not prismatic')
        if force_limit is None:
            if joint.actfrclimited == mujoco.mjtLimited.mjLIMITED_FALSE or \
                    not joint.actfrcrange[1] > 0:
                raise ValueError(f'joint {joint_name!r} has no effort limit: give force_limit')
            force_limit = float(joint.actfrcrange[1])
        if not (np.isfinite(force_limit) and force_limit > 0):
            raise ValueError(f'force_limit must be a finite number > 0 (N), not {force_limit!r}')
        self.force_limit = float(force_limit)
        if not (np.isfinite(rope_stiffness) and rope_stiffness >= 0):
            raise ValueError(f'rope_stiffness must be a finite number >= 0 (N), not '
                             f'{rope_stiffness!r}')
        roped = rope_stiffness > 0
        if roped and SHEAVE_NATURAL_FREQUENCY * self.step_ns / NS_PER_S > MAX_SHEAVE_STEP:
            raise ValueError(f'with a rope, physics_rate must be at least '
                             f'{SHEAVE_NATURAL_FREQUENCY / MAX_SHEAVE_STEP:g} Hz (the '
                             f'sheave\'s loops), not {physics_rate!r}')
        driven = add_sheave(spec, joint) if roped else joint_name
        if roped:  # a car ringing on its rope at the end floor must not strike the travel
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        self.car_link = spec.joint(joint_name).parent.name  # the car's body: the IMU's frame
        add_accelerometer(spec, self.car_link)
        # The drive's whole force, gravity's share included, is bounded by the limit.
        driven_joint = spec.joint(driven)
        driven_joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        driven_joint.actfrcrange = [-self.force_limit, self.force_limit]
        actuator = spec.add_actuator(name=ACTUATOR_NAME, target=driven,
                                     trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = [-self.force_limit, self.force_limit]
        self.door_joints = tuple(j.name for j in spec.joints if j.name in DOOR_JOINT_NAMES)
        door_limits = [_add_door_drive(spec, name) for name in self.door_joints]
        spec.option.timestep = self.step_ns / NS_PER_S
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        self._model = spec.compile()
        self._data = mujoco.MjData(self._model)
        model = self._model
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
        self._qpos = int(model.jnt_qposadr[joint_id])
        self._dof = int(model.jnt_dofadr[joint_id])
        self.lower, self.upper = (float(x) for x in model.jnt_range[joint_id])
        if not self.lower <= initial_position <= self.upper:
            raise ValueError(f'initial_position {initial_position!r} m is outside the joint\'s '
                             f'travel [{self.lower!r}, {self.upper!r}] m')
        self.initial_position = float(initial_position)
        self.mass = float(model.body_subtreemass[model.jnt_bodyid[joint_id]])  # kg
        mujoco.mj_forward(model, self._data)
        # m/s^2: gravity's pull against the joint's +axis (9.81 for a joint along +z).
        self.gravity = float(-np.dot(model.opt.gravity, self._data.xaxis[joint_id]))
        # N: the force that holds the car against gravity, m g. Without a rope it is
        # MuJoCo's own gravity force on the car's joint (its bias at rest), the sum over the
        # car's bodies (the body and its door panels), which may differ from m g by an ulp:
        # the car at rest then stays exactly where it is.
        self._weight = float(self._data.qfrc_bias[self._dof]) if not roped else \
            self.mass * self.gravity
        self.rope = Rope(rope_stiffness, rope_damping, machine_room_height, self.mass,
                         self.gravity, self.upper) if roped else None
        driven_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, driven)
        self._driven_qpos = int(model.jnt_qposadr[driven_id])
        self._driven_dof = int(model.jnt_dofadr[driven_id])
        # The law's loop mass, the trajectory law's feed-forward mass, and the map from the
        # car's reference to the driven coordinate: sigma(p) = slope p + offset.
        loop_mass, w = ((SHEAVE_MASS, SHEAVE_NATURAL_FREQUENCY) if roped
                        else (self.mass, float(natural_frequency)))
        self._feed_mass = self.mass + (SHEAVE_MASS if roped else 0.0)
        self._slope, self._offset = (self.rope.slope, self.rope.offset) if roped else (1.0, 0.0)
        self._kp, self._kd = loop_mass * w * w, 2.0 * loop_mass * w  # trajectory: PD
        self._kv, self._ki = 2.0 * loop_mass * w, loop_mass * w * w  # velocity: PI
        self.imu = Accelerometer(model, self.step_ns, imu_rate, imu_noise_density)
        self._doors = [_DoorDrive(model, self._data, name, limit, float(natural_frequency))
                       for name, limit in zip(self.door_joints, door_limits)]
        self.reset()

    # ------------------------------------------------------------------ state
    @property
    def time_ns(self):
        """Simulated time since the start or the last reset (ns, int)."""
        return self._steps * self.step_ns

    @property
    def position(self):
        """The car's joint position, in m."""
        return float(self._data.qpos[self._qpos])

    @property
    def velocity(self):
        """The car's joint velocity, in m/s."""
        return float(self._data.qvel[self._dof])

    @property
    def door_positions(self):
        """Each door joint's position (its panel's travel from closed), m, as door_joints."""
        return [float(self._data.qpos[door.qpos]) for door in self._doors]

    @property
    def door_velocities(self):
        """Each door joint's velocity, m/s, as door_joints."""
        return [float(self._data.qvel[door.dof]) for door in self._doors]

    @property
    def door_efforts(self):
        """Each door motor's force in the last step (N), as door_joints."""
        return [float(self._data.actuator_force[door.actuator]) for door in self._doors]

    @property
    def effort(self):
        """The drive's force in the last step (N, clamped to the force limit)."""
        return float(self._data.actuator_force[0])

    def reset(self):
        """Put the car at rest at its initial position, time 0, and drop every command."""
        mujoco.mj_resetData(self._model, self._data)
        self._data.qpos[self._qpos] = self.initial_position
        if self.rope is not None:  # the car hangs at rest: the rope holds m g
            self._data.qpos[self._driven_qpos] = self.rope.sheave_position(
                self.initial_position)
            self._set_rope()
        mujoco.mj_forward(self._model, self._data)
        self.imu.reset()
        self._steps = 0
        # Trajectory mode: (start ns, Knots) in start order; none: hold the initial position.
        self._trajectories = []
        # Velocity mode: the held command (m/s) and its integral, the commanded position (m).
        self._velocity_command = 0.0
        self._command_position = self.initial_position
        for door in self._doors:  # closed, at rest, no command
            door.velocity_command = door.command_position = 0.0

    # --------------------------------------------------------------- commands
    def set_trajectory(self, knots, start_ns=0, doors=None):
        """Follow ``knots`` from ``start_ns`` on (ns; 0: now), replacing what starts later.

        As joint_trajectory_controller: trajectories received earlier are followed until this
        one's start; one whose end lies in the past is refused.

        :param knots: :class:`~lift_kinematics.plan.knots.Knots` (see :func:`check_knots`)
        :param doors: {door joint: Knots at the same times} (others ignored); a door joint
            without them is held closed
        :return: the time its last point is reached (ns)
        :raises ValueError: in velocity mode, for bad knots, or a trajectory already ended
        """
        if self.command != 'trajectory':
            raise ValueError('this drive follows velocity commands, not trajectories')
        check_knots(knots)
        doors = {name: knots for name, knots in (doors or {}).items()
                 if name in self.door_joints}
        for name, door_knots in doors.items():
            check_knots(door_knots)
            if not np.array_equal(door_knots.time_ns, knots.time_ns):
                raise ValueError(f'door joint {name!r} needs a point at each time of the car')
        start_ns = int(start_ns) or self.time_ns
        end_ns = start_ns + int(knots.time_ns[-1])
        if end_ns < self.time_ns:
            raise ValueError(f'the trajectory ended at {end_ns * 1e-9:.9f} s, before now '
                             f'({self.time_ns * 1e-9:.9f} s)')
        joints = {None: knots, **doors}  # None: the car's
        joints = {name: Knots(*(np.array(x, dtype=dtype) for x, dtype in zip(
            k, (np.int64, np.float64, np.float64, np.float64)))) for name, k in joints.items()}
        now_ns = self.time_ns
        kept = [(s, k) for s, k in self._trajectories if s < start_ns]
        # The one followed now and any starting later: older ones are done with.
        current = max((i for i, (s, _) in enumerate(kept) if s <= now_ns), default=0)
        self._trajectories = kept[current:] + [(start_ns, joints)]
        return end_ns

    def set_velocity(self, velocity, doors=()):
        """Hold velocity command ``velocity`` (m/s, finite) from now on.

        :param doors: the door joints' velocity commands (m/s, as door_joints; none: those
            held stay)
        """
        if self.command != 'velocity':
            raise ValueError('this drive follows trajectories, not velocity commands')
        doors = list(doors)
        if doors and len(doors) != len(self._doors):
            raise ValueError(f'{len(doors)} door velocity commands for '
                             f'{len(self._doors)} door joints')
        if not all(np.isfinite(v) for v in [velocity, *doors]):
            raise ValueError(f'the velocity command must be finite, not {[velocity, *doors]!r}')
        self._velocity_command = float(velocity)
        for door, command in zip(self._doors, doors):
            door.velocity_command = float(command)

    def reference(self, t_ns, door=None):
        """Return the trajectory drive's p, v, a (arrays) at times ``t_ns`` (ns).

        The car's, or door joint ``door``'s. Before any trajectory: the initial position at
        rest (a door joint: closed); a trajectory without the door joint holds it closed.
        """
        t_ns = np.atleast_1d(np.asarray(t_ns, dtype=np.int64))
        p = np.full(t_ns.shape, self.initial_position if door is None else 0.0)
        v, a = np.zeros(t_ns.shape), np.zeros(t_ns.shape)
        starts = np.array([s for s, _ in self._trajectories], dtype=np.int64)
        active = np.searchsorted(starts, t_ns, side='right') - 1
        for index in np.unique(active[active >= 0]):
            start_ns, joints = self._trajectories[index]
            now = active == index
            if door in joints:
                p[now], v[now], a[now] = interpolate(joints[door], t_ns[now] - start_ns)
            else:
                p[now] = 0.0  # held closed
        return p, v, a

    # ---------------------------------------------------------------- physics
    def advance(self, steps):
        """Step the physics ``steps`` times (>= 0), the drive's law computed before each step."""
        if steps <= 0:
            return
        data = self._data
        qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
        q, dof = self._driven_qpos, self._driven_dof
        limit, m_g = self.force_limit, self._weight
        slope, offset = self._slope, self._offset
        step, first = self._stepper(), self._steps
        if self.command == 'trajectory':
            t_ns = self.time_ns + self.step_ns * np.arange(steps, dtype=np.int64)
            p_ref, v_ref, a_ref = (x.tolist() for x in self.reference(t_ns))
            feed, kp, kd = self._feed_mass, self._kp, self._kd
            doors = [door.tracker(self.reference(t_ns, door.name)) for door in self._doors]
            for k in range(steps):
                u = (feed * a_ref[k] + m_g + kp * (slope * p_ref[k] + offset - qpos[q])
                     + kd * (slope * v_ref[k] - qvel[dof]))
                ctrl[0] = min(max(u, -limit), limit)
                for track in doors:
                    track(k)
                step(first + k)
        else:
            v_cmd, kv, ki = self._velocity_command, self._kv, self._ki
            dt = self.step_ns / NS_PER_S
            command_position = self._command_position
            doors = [door.follower(dt) for door in self._doors]
            for k in range(steps):
                u = (m_g + kv * (slope * v_cmd - qvel[dof])
                     + ki * (slope * command_position + offset - qpos[q]))
                ctrl[0] = min(max(u, -limit), limit)
                for follow in doors:
                    follow()
                step(first + k)
                command_position += v_cmd * dt
            self._command_position = command_position
            for door, follow in zip(self._doors, doors):
                door.command_position = follow.position()
        self._steps += steps

    def _stepper(self):
        """Return ``step(index)``: one mj_step from step ``index``, with the rope and the IMU.

        Before the step the rope's stiffness and damping are set for its length; after it the
        accelerometer keeps its reading if ``index`` is on its grid (never at time 0).
        """
        model, data, mj_step = self._model, self._data, mujoco.mj_step
        every, imu, step_ns = self.imu.every, self.imu, self.step_ns
        if self.rope is None and not every:
            return lambda index: mj_step(model, data)
        set_rope = self._set_rope if self.rope is not None else (lambda: None)

        def step(index):
            set_rope()
            mj_step(model, data)
            if every and index % every == 0 and index:
                imu.sample(data, index * step_ns)
        return step

    def _set_rope(self):
        """Set the rope tendon's stiffness and damping for the car's position now."""
        k, c = self.rope.spring(self._data.qpos[self._qpos])
        self._model.tendon_stiffness[0] = k
        self._model.tendon_damping[0] = c

    def take_imu(self):
        """Return the accelerometer's samples since the last call: (stamps ns, (n, 3) m/s^2).

        Stamped with the simulated time of the state each was taken at; the specific force
        in the car's frame, x and y lateral, z along the joint (+g at rest).
        """
        return self.imu.take()


def _add_door_drive(spec, name):
    """Add door joint ``name``'s motor to ``spec``; return its force limit (URDF effort, N)."""
    joint = spec.joint(name)
    if joint.type != mujoco.mjtJoint.mjJNT_SLIDE:
        raise ValueError(f'door joint {name!r} is not prismatic')
    if joint.actfrclimited == mujoco.mjtLimited.mjLIMITED_FALSE or not joint.actfrcrange[1] > 0:
        raise ValueError(f'door joint {name!r} has no effort limit')
    limit = float(joint.actfrcrange[1])
    actuator = spec.add_actuator(name=name + DOOR_ACTUATOR_SUFFIX, target=name,
                                 trntype=mujoco.mjtTrn.mjTRN_JOINT)
    actuator.set_to_motor()
    actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    actuator.ctrlrange = [-limit, limit]
    return limit


class _DoorDrive:
    """One door panel's motor and the car's drive law on it (see the module docstring)."""

    def __init__(self, model, data, name, limit, w):
        """Find the joint and motor of door joint ``name``; gains from ``w`` (rad/s)."""
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        self.name, self.limit, self._data = name, limit, data
        self.qpos, self.dof = int(model.jnt_qposadr[joint_id]), int(model.jnt_dofadr[joint_id])
        self.actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR,
                                          name + DOOR_ACTUATOR_SUFFIX)
        self.mass = float(model.body_subtreemass[model.jnt_bodyid[joint_id]])  # kg
        mujoco.mj_forward(model, data)
        self.gravity = float(-np.dot(model.opt.gravity, data.xaxis[joint_id]))  # along +axis
        self.kp, self.kd = self.mass * w * w, 2.0 * self.mass * w  # trajectory: PD
        self.kv, self.ki = 2.0 * self.mass * w, self.mass * w * w  # velocity: PI
        self.velocity_command = self.command_position = 0.0

    def tracker(self, reference):
        """Return ``track(k)``: set the motor for step k of the reference arrays (p, v, a)."""
        p_ref, v_ref, a_ref = (x.tolist() for x in reference)
        qpos, qvel, ctrl, q, dof = self._data.qpos, self._data.qvel, self._data.ctrl, \
            self.qpos, self.dof
        m, m_g, kp, kd, limit, index = self.mass, self.mass * self.gravity, self.kp, self.kd, \
            self.limit, self.actuator

        def track(k):
            u = m * a_ref[k] + m_g + kp * (p_ref[k] - qpos[q]) + kd * (v_ref[k] - qvel[dof])
            ctrl[index] = min(max(u, -limit), limit)
        return track

    def follower(self, dt):
        """Return ``follow()``: set the motor for one step of ``dt`` s on the velocity command.

        ``follow.position()`` is the commanded position (the command's integral) reached.
        """
        qpos, qvel, ctrl, q, dof = self._data.qpos, self._data.qvel, self._data.ctrl, \
            self.qpos, self.dof
        v_cmd, m_g, kv, ki, limit, index = self.velocity_command, self.mass * self.gravity, \
            self.kv, self.ki, self.limit, self.actuator
        commanded = [self.command_position]

        def follow():
            u = m_g + kv * (v_cmd - qvel[dof]) + ki * (commanded[0] - qpos[q])
            ctrl[index] = min(max(u, -limit), limit)
            commanded[0] += v_cmd * dt
        follow.position = lambda: commanded[0]
        return follow
