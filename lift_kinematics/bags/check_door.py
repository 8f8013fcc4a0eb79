"""check-bag's door check: no ``~/reference`` set-point moves while the car's door is not CLOSED.

The node publishes ``~/car_state`` at every door transition, stamped with its exact instant
(and on every other change, and at least once a second). The door's state over time is
rebuilt from those messages, run of the node by run: each message's ``door_state`` holds from
its header.stamp until the next message's stamp (so at a transition's stamp the new state
holds; of messages sharing one stamp, the last one received). A set-point moves

- at its stamp, where its velocity or acceleration is not zero: the door must be CLOSED at
  that stamp;
- since the set-point before it (in the same run), where its position differs from that one's:
  the door must be CLOSED at some instant from that set-point's stamp to its own. A motion
  that ends at rest at the instant the door starts opening, or fits between two set-points
  (at a low publish_rate), moved while the door was closed; a re-home with the door open, or
  a motion between set-points during which the door never closed, did not.

A set-point before the first car state of its run, where the door's state is not in the bag,
is counted, not checked. Within a run of the node the car-state stamps must never go
backwards, and each ``door_state`` must be one of CarState's four. A bag without
``~/car_state`` (an older recording, like the golden bag) passes, and the report says that
the door was not checked.
"""

import numpy as np

from lift_kinematics.bags.read import num, time_ns
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING

# CarState's door_state codes (DOOR_CLOSED=0, DOOR_OPENING=1, DOOR_OPEN=2, DOOR_CLOSING=3).
DOOR_STATES = (CLOSED, OPENING, OPEN, CLOSING)
_CLOSED_CODE = DOOR_STATES.index(CLOSED)


def _name(code):
    """Return the name of a door_state code, or say that it is none."""
    return DOOR_STATES[code] if 0 <= code < len(DOOR_STATES) else f'unknown door_state {code}'


def _where(topic, index, stamp_ns):
    """Name car-state message ``index`` of ``topic`` (a bag_read Topic) with its stamp."""
    return f'message #{index} on {topic.name} (log time {topic.log_ns[index]} ns, stamp ' \
           f'{stamp_ns} ns)'


def _check_states(topic, stamps, codes, runs, report):
    """Fail car states whose stamp goes backwards within a run, or whose door_state is unknown."""
    backwards = [f'{_where(topic, k, stamps[k])} after stamp {stamps[k - 1]} ns'
                 for run in runs for k in run[1:][np.diff(stamps[run]) < 0]]
    if backwards:
        report.fail_each(f'{topic.name} header.stamp runs backwards within a run of the node',
                         backwards)
    unknown = [f'{_where(topic, k, stamps[k])}: {codes[k]}'
               for k in np.flatnonzero(codes >= len(DOOR_STATES))]
    if unknown:
        report.fail_each(f'{topic.name} messages with a door_state that is none of '
                         f'{", ".join(f"{c} {n}" for c, n in enumerate(DOOR_STATES))}', unknown)


def _door_moves(stream, points, topic, run, stamps, codes):
    """Return (problems, set-points not checked) for set-points ``points`` of one run.

    :param run: the indices of the run's car states on ``topic``, in the order received
    :param stamps: the stamps (ns) of all car states on ``topic``
    :param codes: their door_state codes
    """
    if run.size == 0:
        return [], points.size
    order = run[np.argsort(stamps[run], kind='stable')]
    stamps, codes = stamps[order], codes[order]
    point_ns = stream.stamp_ns[points]
    # The car state in force at each set-point's stamp, -1 before the run's first one.
    state = np.searchsorted(stamps, point_ns, side='right') - 1
    known = state >= 0
    door = np.where(known, codes[np.maximum(state, 0)], _CLOSED_CODE)
    values = stream.values
    moving = (values['velocity'][points] != 0.0) | (values['acceleration'][points] != 0.0)
    position = values['position'][points]
    moved = np.zeros(points.size, dtype=bool)
    moved[1:] = position[1:] != position[:-1]
    # Whether a car state from the previous set-point's to this one's says CLOSED.
    closed = np.concatenate([[0], np.cumsum(codes == _CLOSED_CODE)])
    low = np.minimum(state, np.roll(state, 1))
    high = np.maximum(state, np.roll(state, 1))
    closed_between = closed[high + 1] - closed[np.maximum(low, 0)] > 0
    judged = known & np.roll(known, 1)
    judged[0] = False
    moving_open = known & moving & (door != _CLOSED_CODE)
    moved_open = judged & moved & ~closed_between & ~moving_open
    problems = []
    for i in np.flatnonzero(moving_open | moved_open):
        point = points[i]
        if moving_open[i]:
            what = (f'velocity {num(values["velocity"][point])} m/s, acceleration '
                    f'{num(values["acceleration"][point])} m/s^2 with the door '
                    f'{_name(door[i])}')
        else:
            what = (f'position {num(position[i])} m, {num(position[i - 1])} m at the '
                    f'set-point before (stamp {point_ns[i - 1]} ns), with the door '
                    f'{_name(door[i])} and never CLOSED in between')
        problems.append(f'{stream.where(point)}, stamp {point_ns[i]} ns: {what} (from '
                        f'{_where(topic, order[state[i]], stamps[state[i]])})')
    return problems, int(np.sum(~known))


def check_door(stream, topic, restarts, report):
    """Check that no set-point of ``stream`` moves while the door is not CLOSED (module doc).

    :param stream: the node's set-points (bag_check's stream of ~/reference: ``stamp_ns``,
        ``log_ns``, ``values``, ``where``, ``run_splits``)
    :param topic: the node's ~/car_state (a bag_read Topic), or None if the bag has none
    :param restarts: the index of the first set-point of each restarted run of the node
    """
    if topic is None or not topic.messages:
        report.info('  ~/car_state not in the bag: the door was not checked (whether a '
                    'set-point moves while the door is not CLOSED)')
        return
    if not all(hasattr(m, 'door_state') for m in topic.messages):
        report.info(f'  {topic.name} has no door_state (recorded by a node older than the '
                    'door): the door was not checked')
        return
    stamps = np.array([time_ns(m.header.stamp) for m in topic.messages], dtype=np.int64)
    codes = np.array([m.door_state for m in topic.messages], dtype=np.int64)
    log_ns = np.array(topic.log_ns, dtype=np.int64)
    runs = np.split(np.arange(stamps.size), stream.run_splits(restarts, log_ns))
    _check_states(topic, stamps, codes, runs, report)
    point_runs = np.split(np.arange(stream.stamp_ns.size), restarts)
    problems, unknown = [], 0
    for points, run in zip(point_runs, runs):
        found, not_checked = _door_moves(stream, points, topic, run, stamps, codes)
        problems += found
        unknown += not_checked
    counts = ', '.join(f'{np.sum(codes == c)} {n}' for c, n in enumerate(DOOR_STATES))
    report.info(f'  {topic.name}: {codes.size} car states ({counts}); '
                f'{stream.stamp_ns.size - unknown} set-points checked against the door'
                + (f', {unknown} before the first car state of their run (door unknown, not '
                   'checked)' if unknown else ''))
    if problems:
        report.fail_each('~/reference set-points that move while the door is not CLOSED',
                         problems)
