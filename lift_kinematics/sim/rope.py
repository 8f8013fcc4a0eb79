"""The car on a compliant rope: a sheave the drive moves, a spring-damper to the car (no ROS).

The rope runs from the machine at the top of the shaft (the traction sheave, at joint
coordinate H, ``machine_room_height``) down to the car at z: its length is L = H - z and its
stiffness k = E A / L (``rope_stiffness`` is E A, in N: the stiffness of one metre of rope),
so the car's vertical natural frequency sqrt(k / m) / (2 pi) is lowest at the bottom floor.
Its damping is given as the damping ratio zeta of the car on the rope, the same at every
length: c = 2 zeta sqrt(k m).

In MuJoCo the sheave is a body of its own on a vertical slide joint whose coordinate s is
where the car would be on a rigid rope (the rope paid out to H - s); a fixed tendon of
length s - z with stiffness k and damping c (updated each step as L changes) pulls the car up
with k (s - z) + c (ds/dt - dz/dt). At rest the rope stretches by m g / k, so the drive holds
the sheave at sigma(p) = p + m g (H - p) / (E A) for the car to hang at p: a linear map,
whose slope 1 - m g / (E A) scales velocities.

The sheave has the machine's inertia referred to the rope (:data:`SHEAVE_MASS`; gravity
compensated, as a sheave on its bearings) and the drive's loops around it are stiff
(:data:`SHEAVE_NATURAL_FREQUENCY`, far above the rope's frequencies), so the car rings at
close to sqrt(k / m) / (2 pi): 0.25 % below it at the bottom of the default shaft, about 2 %
below at the top floor, where the rope is short and stiff (the two-mass system's exact
modes: :meth:`Rope.coupled_frequency`).
"""

import math

import mujoco
import numpy as np

SHEAVE_BODY, SHEAVE_JOINT, ROPE_TENDON = 'lift_sheave', 'lift_sheave_joint', 'lift_rope'
# kg: the traction machine's inertia (sheave and motor) referred to the rope.
SHEAVE_MASS = 1000.0
# rad/s: the natural frequency of the drive's loops around the sheave (critically damped);
# stiff against the rope (3-10 Hz here), stable at 1 kHz steps (w dt = 0.3).
SHEAVE_NATURAL_FREQUENCY = 300.0
# The largest w dt of the sheave's loops (explicit steps): the lowest physics rate with a rope.
MAX_SHEAVE_STEP = 0.5
DEFAULT_MACHINE_ROOM_HEIGHT = 40.0  # m: 4 m above the top floor of urdf/lift_car.urdf
# The damping ratio of a car on its rope: a few per cent, as structures ring; set yours from
# a measured decay (the ratio is ln(a_n / a_n+1) / (2 pi), nearly, of successive peaks).
DEFAULT_ROPE_DAMPING = 0.05


class Rope:
    """The rope of a car of ``mass`` (kg) under ``gravity`` (m/s^2); see the module docstring.

    :param stiffness: E A (N, > 0)
    :param damping_ratio: zeta of the car on the rope (0 - 1)
    :param machine_height: H, the rope's upper end in joint coordinates (m), above the travel
    :param upper: the joint's upper travel (m); the rope must be longer than 0 there
    :raises ValueError: naming the bad value
    """

    def __init__(self, stiffness, damping_ratio, machine_height, mass, gravity, upper):
        """Check the values and keep them."""
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f'rope_stiffness must be a finite number > 0 (N), not '
                             f'{stiffness!r}')
        if not 0.0 <= damping_ratio <= 1.0:
            raise ValueError(f'rope_damping must be 0 to 1 (a damping ratio), not '
                             f'{damping_ratio!r}')
        if not (math.isfinite(machine_height) and machine_height > upper):
            raise ValueError(f'machine_room_height {machine_height!r} m must be above the '
                             f'joint\'s travel (up to {upper!r} m)')
        self.stiffness, self.damping_ratio = float(stiffness), float(damping_ratio)
        self.machine_height, self.mass = float(machine_height), float(mass)
        # sigma(p) = slope p + offset: where the sheave holds a car hanging at rest at p.
        stretch = self.mass * gravity / self.stiffness  # m of stretch per m of rope at rest
        self.slope = 1.0 - stretch
        self.offset = stretch * self.machine_height

    def length(self, position):
        """Return the rope's length L = H - z (m) with the car at ``position`` (m)."""
        return self.machine_height - position

    def spring(self, position):
        """Return (k in N/m, c in N s/m) of the rope with the car at ``position`` (m)."""
        k = self.stiffness / (self.machine_height - position)
        return k, 2.0 * self.damping_ratio * math.sqrt(k * self.mass)

    def sheave_position(self, position):
        """Return sigma(p): the sheave's coordinate (m) for the car to hang at rest at p."""
        return self.slope * np.asarray(position) + self.offset

    def natural_frequency(self, position):
        """Return sqrt(k / m) / (2 pi) (Hz), k = E A / L with the car at ``position`` (m)."""
        return math.sqrt(self.spring(position)[0] / self.mass) / (2.0 * math.pi)

    def coupled_frequency(self, position, sheave_mass=SHEAVE_MASS,
                          sheave_frequency=SHEAVE_NATURAL_FREQUENCY):
        """Return the damped frequency (Hz) of the car's mode with the sheave in its loops.

        The linear two-mass system (sheave on the drive's PD spring and damper, the car on
        the rope) at ``position``; its mode nearest sqrt(k / m).
        """
        k, c = self.spring(position)
        kp, kd = sheave_mass * sheave_frequency ** 2, 2.0 * sheave_mass * sheave_frequency
        m, big = self.mass, sheave_mass
        system = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                           [-(kp + k) / big, k / big, -(kd + c) / big, c / big],
                           [k / m, -k / m, c / m, -c / m]])
        frequencies = np.abs(np.linalg.eigvals(system).imag) / (2.0 * math.pi)
        return float(frequencies[np.argmin(np.abs(frequencies - self.natural_frequency(
            position)))])


def add_sheave(spec, car_joint):
    """Add the sheave body, its slide joint and the rope's tendon to ``spec`` (an MjSpec).

    :param car_joint: the car's prismatic joint (an MjsJoint); the sheave's joint has its
        axis, so both coordinates are along it
    :return: the sheave's joint name
    """
    sheave = spec.worldbody.add_body(name=SHEAVE_BODY)
    sheave.mass = SHEAVE_MASS
    sheave.inertia = [1.0, 1.0, 1.0]  # kg m^2: it only slides
    sheave.gravcomp = 1.0
    sheave.add_joint(name=SHEAVE_JOINT, type=mujoco.mjtJoint.mjJNT_SLIDE,
                     axis=list(car_joint.axis))
    tendon = spec.add_tendon(name=ROPE_TENDON)
    tendon.springlength = [0.0, 0.0]  # the spring's force is k (s - z)
    tendon.wrap_joint(SHEAVE_JOINT, 1.0)  # length s - z: the rope's stretch
    tendon.wrap_joint(car_joint.name, -1.0)
    return SHEAVE_JOINT
