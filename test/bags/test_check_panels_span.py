"""check_panels' door motions, rebuilt from car states: the panels' state and velocity span."""

from types import SimpleNamespace

from lift_kinematics.bags.check_panels import DoorMotions
import numpy as np
from support.bag_records import time_msg

NS = 1_000_000_000
OPENING, CLOSING, CLOSED, OPEN = 1, 3, 0, 2  # CarState's door codes


def _state(t_ns, door_state, position=0.0, velocity=0.0, acceleration=0.0):
    """Return a power door's car state at ``t_ns`` (0.2 m travel, 0.5 m/s, 1 m/s^2, 10 m/s^3)."""
    return SimpleNamespace(header=SimpleNamespace(stamp=time_msg(t_ns)), door_state=door_state,
                           door_position=position, door_velocity=velocity,
                           door_acceleration=acceleration, door_travel=0.2,
                           door_max_velocity=0.5, door_max_acceleration=1.0, door_max_jerk=10.0)


def _door():
    """Return the door motions of an opening at 1 s and, once open, a closing at 3 s."""
    return DoorMotions([_state(0, CLOSED), _state(NS, OPENING), _state(2 * NS, OPEN, 0.2),
                        _state(3 * NS, CLOSING, 0.2), _state(5 * NS, CLOSED)])


def _sampled(door, t0_ns, t1_ns):
    """Return (lowest, highest) panel velocity over a dense grid of [t0_ns, t1_ns] and its ends."""
    grid = np.unique(np.append(np.linspace(t0_ns, t1_ns, 4001).astype(np.int64), t1_ns))
    velocities = [(door.state(int(t)) or SimpleNamespace(velocity=0.0)).velocity for t in grid]
    return min(velocities), max(velocities)


def test_the_velocity_span_is_the_panels_own_over_any_interval():
    door = _door()
    opening_ns = int(door.starts[0])
    assert door.state(opening_ns - 1) is None  # before the first door motion
    for t0_ns, t1_ns in [(0, opening_ns), (opening_ns, opening_ns + NS // 10),
                         (opening_ns + NS // 10, opening_ns + NS // 3), (0, 6 * NS),
                         (int(1.5 * NS), int(3.5 * NS)), (int(3.2 * NS), int(3.3 * NS))]:
        low, high = door.velocity_span(t0_ns, t1_ns)
        want_low, want_high = _sampled(door, t0_ns, t1_ns)
        assert low <= want_low + 1e-12 and high >= want_high - 1e-12, (t0_ns, t1_ns)
        assert abs(low - want_low) < 1e-4 and abs(high - want_high) < 1e-4, (t0_ns, t1_ns)
    assert door.velocity_span(0, opening_ns) == (0.0, 0.0)  # closed at rest
    assert door.velocity_span(int(2.5 * NS), 3 * NS) == (0.0, 0.0)  # open at rest
    peak = max(door.velocity_span(0, 6 * NS)[1], -door.velocity_span(0, 6 * NS)[0])
    assert 0.0 < peak <= 0.5  # the door limit
