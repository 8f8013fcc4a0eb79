"""An accelerometer on the car floor of the MuJoCo car: the specific force a real sensor gives.

MuJoCo's ``accelerometer`` sensor at a site at the car's origin (the car floor in
urdf/lift_car.urdf) gives the specific force in the car's frame: the car's acceleration minus
gravity's, so +g upward at rest (9.81 m/s^2 on z). The car slides on one vertical joint and
there is no guide-rail roughness model: the lateral axes x and y are zero, apart from noise.

Samples are taken every ``every`` physics steps at the state the step starts from (MuJoCo
computes its sensors in the step's forward pass), never at time 0 (a stamp of 0 reads as
unstamped in ROS). White noise of density N (m/s^2/sqrt(Hz), one-sided) is added to each
axis with standard deviation N sqrt(f_s) at sample rate f_s (Kalibr's convention for a
sensor's discrete noise), from a generator seeded with :data:`NOISE_SEED` at every reset, so
a run repeats.
"""

import math

import mujoco
import numpy as np

SITE, SENSOR = 'lift_car_floor', 'lift_car_accelerometer'
NOISE_SEED = 18738  # the generator's seed at each reset
DEFAULT_RATE = 500.0  # Hz: analysers sample at 256 Hz or more; 2 steps at 1 kHz


def add_accelerometer(spec, car_body):
    """Add the floor site and its accelerometer to ``spec`` on body ``car_body`` (a name)."""
    site = spec.body(car_body).add_site(name=SITE, pos=[0.0, 0.0, 0.0])
    spec.add_sensor(name=SENSOR, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site.name)


class Accelerometer:
    """The samples of the sensor (see the module docstring), taken by the physics loop.

    :param model: the compiled MjModel with the sensor
    :param step_ns: the physics step (ns)
    :param rate: samples per second of simulated time (Hz); 0: none. Its period must be a
        whole number of physics steps
    :param noise_density: N (m/s^2/sqrt(Hz), >= 0)
    :raises ValueError: naming the bad value
    """

    def __init__(self, model, step_ns, rate, noise_density):
        """Check the rate against the step; start with no samples."""
        if not (math.isfinite(rate) and rate >= 0.0):
            raise ValueError(f'imu_rate must be a finite number >= 0 (Hz), not {rate!r}')
        if not (math.isfinite(noise_density) and noise_density >= 0.0):
            raise ValueError(f'imu_noise_density must be a finite number >= 0, not '
                             f'{noise_density!r}')
        self.every = 0  # physics steps per sample; 0: off
        if rate > 0.0:
            steps = 1e9 / (rate * step_ns)
            self.every = round(steps)
            if self.every < 1 or abs(steps - self.every) > 1e-6 * steps:
                raise ValueError(f'imu_rate {rate!r} Hz: its period must be a whole number '
                                 f'of physics steps ({step_ns} ns)')
        self.rate = 1e9 / (self.every * step_ns) if self.every else 0.0
        self.sigma = noise_density * math.sqrt(self.rate)  # m/s^2 a sample
        self._address = int(model.sensor_adr[mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_SENSOR, SENSOR)])
        self.reset()

    def reset(self):
        """Drop the samples not taken yet and re-seed the noise."""
        self._times, self._values = [], []
        self._noise = np.random.default_rng(NOISE_SEED)

    def sample(self, data, t_ns):
        """Keep the sensor's reading in ``data`` (an MjData after a step) as of ``t_ns``."""
        self._times.append(t_ns)
        self._values.append(data.sensordata[self._address:self._address + 3].copy())

    def take(self):
        """Return (stamps in ns, (n, 3) specific forces in m/s^2) since the last take."""
        times = np.array(self._times, dtype=np.int64)
        values = np.array(self._values, dtype=np.float64).reshape(-1, 3)
        if self.sigma:
            values += self._noise.normal(0.0, self.sigma, values.shape)
        self._times, self._values = [], []
        return times, values
