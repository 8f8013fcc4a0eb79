"""Mutated copies of right bags, each changed in one way, with the verdict check-bag owes it.

The bases are right bags: the golden bag (test/golden/, a node recorded in real time:
journeys, goals, a re-target, a cancel, a stop; no outputs, no ~/car_state) and the session
(:mod:`support.session_bag`: goals, a re-target, door openings and every output). A
:class:`Mutation` changes a base's records (:mod:`support.bag_records`) and, for the
metadata, its files; its ``verdict`` is ``'fail'`` (with a phrase one of the report's
problems must hold), ``'pass'`` (a right bag: only losses, or what the node may send), or
``'cut'`` (passes as a cut recording: exit 3). :func:`random_losses` drops 1 to 50 messages
of random topics at random places: a right bag that must pass.

``item`` names the entry of issue 23 ("check-bag: never pass a wrong bag, never fail a right
one") whose verdict check-bag had wrong before its fix (0: right all along).
"""

import dataclasses
import functools
import random
from typing import Callable, Optional

import numpy as np
from support.bag_records import (
    read_records, stamp_ns, STORE, time_msg, with_stamp, write_records)
from support.constants import GOLDEN as GOLDEN_BAG
from support.session_bag import FOUR_JERK_RATINGS, RATINGS, session_records

GOLDEN, SESSION, FOUR_JERKS = 'golden', 'session', 'four-jerks'
BASES = (GOLDEN, SESSION)  # the four-jerk session (FOUR_JERKS) has mutations of its own
# Topics a loss may hit in a right bag: every stream, the car state, the trajectories. Not
# ~/journey: reliable and transient local, its announcements reach the recorder (a bag
# without one fails: its motion cannot be rebuilt).
LOSSES = ('reference', 'reference_velocity', 'joint_states', 'velocity_command', 'car_state',
          'joint_trajectory')


@functools.lru_cache(maxsize=None)
def base_records(base):
    """Return the records of a base bag (their CDR bytes kept: a copy writes fast)."""
    if base == GOLDEN:
        return tuple(read_records(GOLDEN_BAG))
    return tuple(dataclasses.replace(r, raw=STORE.serialize_cdr(r.message, r.msgtype))
                 for r in session_records(FOUR_JERK_RATINGS if base == FOUR_JERKS
                                          else RATINGS))


@dataclasses.dataclass(frozen=True)
class Mutation:
    """One change of a base bag and the verdict check-bag owes the result (module doc)."""

    name: str
    kind: str
    base: str
    change: Callable
    verdict: str
    problem: str = ''
    files: Optional[Callable] = None
    options: dict = dataclasses.field(default_factory=dict)
    item: int = 0

    @property
    def id(self):
        """The test id: base and name."""
        return f'{self.base}-{self.name}'

    def write(self, path):
        """Write the mutated base bag at ``path`` (files changed too); return ``path``."""
        write_records(path, self.change(list(base_records(self.base))))
        if self.files is not None:
            self.files(path)
        return path


def kind_of(record):
    """Return the node topic kind of ``record`` (``reference``, ``journey``, ...)."""
    return record.topic.rsplit('/', 1)[1]


def of_kind(records, kind):
    """Return the indices in ``records`` of the records of topic kind ``kind``."""
    return [k for k, r in enumerate(records) if kind_of(r) == kind]


def drop(records, indices):
    """Return ``records`` without those at ``indices``."""
    gone = set(indices)
    return [r for k, r in enumerate(records) if k not in gone]


def replace(records, index, **changes):
    """Return ``records`` with record ``index``'s message fields ``changes``."""
    out = list(records)
    out[index] = out[index].replaced(**changes)
    return out


def _moving(records):
    """Return the indices (in ``records``) of the set-points whose velocity is not 0."""
    return [k for k in of_kind(records, 'reference') if records[k].message.velocity != 0.0]


def middle_moving(records, fraction=0.5):
    """Index of the moving set-point ``fraction`` of the way through the moving ones."""
    moving = _moving(records)
    return moving[int(fraction * (len(moving) - 1))]


def _nth(records, kind, index):
    """Return the position in ``records`` of the ``index``-th record of ``kind``."""
    return of_kind(records, kind)[index]


def _set_point_number(records, index):
    """Return which set-point (0, 1, ...) record ``index`` is."""
    return of_kind(records, 'reference').index(index)


def _value(kind, velocity):
    """Return the message fields of a ``kind`` value topic holding ``velocity`` (m/s)."""
    return {'data': velocity} if kind == 'reference_velocity' else {
        'data': np.array([velocity], dtype=np.float64)}


def _data(record):
    return float(np.squeeze(record.message.data))


def _journey(records, journey_id):
    """Return the position of the ~/journey record of ``journey_id``."""
    return next(k for k in of_kind(records, 'journey')
                if records[k].message.journey_id == journey_id)


def _set_points_of(records, journey_id):
    return [k for k in of_kind(records, 'reference')
            if records[k].message.journey_id == journey_id]


def _stamp(record):
    return stamp_ns(record.message.header.stamp)


def _shift_stamp(records, index, delta_ns):
    out = list(records)
    out[index] = dataclasses.replace(out[index], message=with_stamp(
        out[index].message, _stamp(out[index]) + delta_ns), raw=None)
    return out


# --- the changes ----------------------------------------------------------------------------

def change_field(pick, **changes):
    """Return a change of the fields ``changes`` of record ``pick(records)`` (an index)."""
    return lambda records: replace(records, pick(records), **changes)


def nudge(field, delta, pick=middle_moving):
    """Return a change adding ``delta`` to ``field`` of set-point ``pick(records)``."""
    def change(records):
        k = pick(records)
        return replace(records, k, **{field: getattr(records[k].message, field) + delta})
    return change


def shift_stamp(pick, delta_ns):
    """Return a change moving the header stamp of record ``pick(records)`` by ``delta_ns``."""
    return lambda records: _shift_stamp(records, pick(records), delta_ns)


def shift_time_from_start(delta_ns, pick=middle_moving):
    """Return a change adding ``delta_ns`` to the time_from_start of set-point ``pick``."""
    def change(records):
        k = pick(records)
        t = stamp_ns(records[k].message.time_from_start) + delta_ns
        return replace(records, k, time_from_start=time_msg(t, 'builtin_interfaces/msg/Duration'))
    return change


def _next_set_point(records, index):
    """Return the position in ``records`` of the set-point after record ``index``'s."""
    points = of_kind(records, 'reference')
    return points[points.index(index) + 1]


def swap_stamps(pick=middle_moving):
    """Return a change swapping the stamps of set-point ``pick`` and the next one."""
    def change(records):
        k = pick(records)
        j = _next_set_point(records, k)
        a, b = _stamp(records[k]), _stamp(records[j])
        return _shift_stamp(_shift_stamp(records, k, b - a), j, a - b)
    return change


def swap_log_order(pick=middle_moving):
    """Return a change: set-point ``pick`` and the next one received the other way round."""
    def change(records):
        k = pick(records)
        j = _next_set_point(records, k)
        out = list(records)
        out[k], out[j] = records[k].at(records[j].log_ns), records[j].at(records[k].log_ns)
        return sorted(out, key=lambda r: r.log_ns)
    return change


def duplicate(pick):
    """Return a change receiving record ``pick(records)`` twice (1 us apart)."""
    def change(records):
        k = pick(records)
        return records[:k + 1] + [records[k].at(records[k].log_ns + 1000)] + records[k + 1:]
    return change


def rest_set_point(records, journey_id=0, last=False):
    """Index of a set-point at rest: of ``journey_id`` (0: rest before any motion)."""
    rest = [k for k in _set_points_of(records, journey_id) if records[k].message.velocity == 0.0
            and records[k].message.acceleration == 0.0]
    return rest[-2] if last else rest[len(rest) // 2]


def lag_after_loss(kind, fraction=0.2):
    """Return the issue's change: one value lost, every later one its previous set-point's."""
    def change(records):
        values = of_kind(records, kind)
        points = of_kind(records, 'reference')
        n = _set_point_number(records, middle_moving(records, fraction))
        out = list(records)
        for m in range(n + 1, min(len(values), len(points))):
            out[values[m]] = out[values[m]].replaced(
                **_value(kind, records[points[m - 1]].message.velocity))
        return drop(out, [values[n]])
    return change


def lag_before_reference_loss(kind, stretch=150, fraction=0.6):
    """Return a change: one set-point lost, the ``stretch`` values before it lag by one."""
    def change(records):
        values = of_kind(records, kind)
        points = of_kind(records, 'reference')
        n = _set_point_number(records, middle_moving(records, fraction))
        out = list(records)
        for m in range(max(n - stretch, 1), n):
            out[values[m]] = out[values[m]].replaced(
                **_value(kind, records[points[m - 1]].message.velocity))
        return drop(out, [points[n]])
    return change


def lag_all(kind, lag=1):
    """Return a change: every value is that of the set-point ``lag`` before its own."""
    def change(records):
        values = of_kind(records, kind)
        points = of_kind(records, 'reference')
        out = list(records)
        for m in range(lag, min(len(values), len(points))):
            out[values[m]] = out[values[m]].replaced(
                **_value(kind, records[points[m - lag]].message.velocity))
        return out
    return change


def off_near_loss(kind, distance, delta=0.5, fraction=0.5):
    """Return a change: value n lost, value n + ``distance`` off by ``delta`` m/s."""
    def change(records):
        values = of_kind(records, kind)
        n = _set_point_number(records, middle_moving(records, fraction))
        k = values[n + distance]
        out = replace(records, k, **_value(kind, _data(records[k]) + delta))
        return drop(out, [values[n]])
    return change


def off_before_stall(kind, length, delta=0.5, fraction=0.5):
    """Return a change: value n off by ``delta``, then ``length`` of both streams lost."""
    def change(records):
        n = _set_point_number(records, middle_moving(records, fraction))
        k = of_kind(records, kind)[n]
        out = replace(records, k, **_value(kind, _data(records[k]) + delta))
        return drop(out, of_kind(records, kind)[n + 1:n + 1 + length]
                    + of_kind(records, 'reference')[n + 1:n + 1 + length])
    return change


def lose(kind, fraction=0.5):
    """Return a change: the value (or set-point, joint state) of one moving set-point lost."""
    def change(records):
        n = _set_point_number(records, middle_moving(records, fraction))
        return drop(records, [of_kind(records, kind)[n]])
    return change


def lose_pair(first, second, distance, fraction=0.5):
    """Return a change: ``first``'s message of set-point n, ``second``'s of n + distance lost."""
    def change(records):
        n = _set_point_number(records, middle_moving(records, fraction))
        return drop(records, [of_kind(records, first)[n],
                              of_kind(records, second)[n + distance]])
    return change


def lose_stretch(kinds, length, fraction=0.5):
    """Return a change: ``length`` consecutive messages of each of ``kinds`` lost (a stall)."""
    def change(records):
        n = _set_point_number(records, middle_moving(records, fraction))
        return drop(records, [k for kind in kinds for k in of_kind(records, kind)[n:n + length]])
    return change


def lose_ends(start, end):
    """Return a change: the first ``start[kind]`` and last ``end[kind]`` messages lost."""
    def change(records):
        gone = []
        for kind, count in start.items():
            gone += of_kind(records, kind)[:count]
        for kind, count in end.items():
            gone += of_kind(records, kind)[len(of_kind(records, kind)) - count:]
        return drop(records, gone)
    return change


def restarted(gap_ns=5_000_000_000, late_ns=500_000_000):
    """Return a change: the node stopped and started again, its session once more, later.

    A copy of every message follows the last, ``gap_ns`` after it in stamps and log times:
    a new run of the node (journey ids from 1 again, at rest where it started). The recorder
    takes the new node's streams only from ``late_ns`` into its first motion (its
    announcements, transient local, all the same).
    """
    def change(records):
        last_ns = max(max(r.log_ns for r in records), max(
            _stamp(r) for r in records if hasattr(r.message, 'header')))
        shift = last_ns + gap_ns - min(r.log_ns for r in records)
        matched = _stamp(records[_journey(records, 1)]) + shift + late_ns
        again = [dataclasses.replace(r, log_ns=r.log_ns + shift, raw=None, message=(
            with_stamp(r.message, _stamp(r) + shift) if hasattr(r.message, 'header')
            and _stamp(r) else r.message)) for r in records]
        return records + [r for r in again if r.log_ns >= matched
                          or kind_of(r) in ('journey', 'joint_trajectory')]
    return change


def interleave_other_node(position=7.0):
    """Return a change: another node's set-point at rest, between two of ours at rest."""
    def change(records):
        k = rest_set_point(records)
        a, b = records[k], records[_next_set_point(records, k)]
        other = dataclasses.replace(
            a, message=with_stamp(dataclasses.replace(a.message, position=position),
                                  (_stamp(a) + _stamp(b)) // 2),
            log_ns=(a.log_ns + b.log_ns) // 2, raw=None)
        return records[:k + 1] + [other] + records[k + 1:]
    return change


def interleave_other_journey(journey_id, delay_ns=5_000_000):
    """Return a change: another node's copy of a journey's set-points, ``delay_ns`` later."""
    def change(records):
        extra = [dataclasses.replace(records[k], message=with_stamp(
            records[k].message, _stamp(records[k]) + delay_ns),
            log_ns=records[k].log_ns + delay_ns, raw=None)
            for k in _set_points_of(records, journey_id)]
        return sorted(records + extra, key=lambda r: r.log_ns)
    return change


def announce(motion, **changes):
    """Return a change of the ~/journey message of motion ``motion`` (its id)."""
    return lambda records: replace(records, _journey(records, motion), **changes)


def announce_stamp(journey_id, delta_ns):
    """Return a change of the header stamp of the ~/journey message of ``journey_id``."""
    return lambda records: _shift_stamp(records, _journey(records, journey_id), delta_ns)


def unannounce(journey_id):
    return lambda records: drop(records, [_journey(records, journey_id)])


def delay_retarget(journey_id, delta_ns):
    """Return a change: a motion announced and streamed ``delta_ns`` later (state unchanged).

    Its set-points keep their stamps; their time_from_start shrinks by ``delta_ns``, so only
    the start state (the previous motion's at the old start) no longer continues it.
    """
    def change(records):
        out = _shift_stamp(records, _journey(records, journey_id), delta_ns)
        for k in _set_points_of(out, journey_id):
            t = stamp_ns(out[k].message.time_from_start) - delta_ns
            out[k] = out[k].replaced(time_from_start=time_msg(
                t, 'builtin_interfaces/msg/Duration'))
        return out
    return change


def car_state(moving=True, fraction=0.5):
    """Return a picker of a car state while the car moves (or at rest)."""
    def pick(records):
        states = [k for k in of_kind(records, 'car_state')
                  if (records[k].message.motion_state != 0) == moving]
        return states[int(fraction * (len(states) - 1))]
    return pick


def door_transition(code, nth=0, then=0):
    """Return a picker of the ``nth`` car state that says door ``code`` after another.

    With ``then``, of the car state that many after it.
    """
    def pick(records):
        states = of_kind(records, 'car_state')
        changes = [k for j, k in zip(states, states[1:])
                   if records[k].message.door_state == code != records[j].message.door_state]
        return states[states.index(changes[nth]) + then]
    return pick


def door_closed_late(delta_ns):
    """Return a change that says a power door's last closing ``delta_ns`` later than it was.

    The car states stamped from its CLOSING transition to its CLOSED one are stamped
    ``delta_ns`` later (nothing else changes): check-bag rebuilds the closing from there, so
    the car's motion that started at the real CLOSED instant moves while the rebuilt panels
    are still open (issue 26's "the car never moved while the panels were open").
    """
    def change(records):
        begin = _stamp(records[door_transition(3, nth=-1)(records)])  # DOOR_CLOSING
        end = _stamp(records[door_transition(0, nth=-1)(records)])  # DOOR_CLOSED
        for k in of_kind(records, 'car_state'):
            if begin <= _stamp(records[k]) <= end:
                records = _shift_stamp(records, k, delta_ns)
        return records
    return change


def trajectory_of(journey_id):
    """Return a picker of the ~/joint_trajectory of motion ``journey_id``."""
    def pick(records):
        start = _stamp(records[_journey(records, journey_id)])
        return next(k for k in of_kind(records, 'joint_trajectory')
                    if _stamp(records[k]) == start)
    return pick


def move_knot(journey_id, index, delta):
    """Return a change moving knot ``index`` of ``journey_id``'s trajectory by ``delta`` m."""
    def change(records):
        k = trajectory_of(journey_id)(records)
        points = list(records[k].message.points)
        points[index] = dataclasses.replace(points[index],
                                            positions=points[index].positions + delta)
        return replace(records, k, points=points)
    return change


def moving_joint_state(records):
    """Index of the joint state of the middle moving set-point."""
    return _nth(records, 'joint_states', _set_point_number(records, middle_moving(records)))


def moving_command(records, fraction=0.5):
    return _nth(records, 'velocity_command',
                _set_point_number(records, middle_moving(records, fraction)))


def moving_value(records, fraction=0.5):
    return _nth(records, 'reference_velocity',
                _set_point_number(records, middle_moving(records, fraction)))


def lose_set_point_change_joint_state(delta=1e-6):
    """Return a change: a moving set-point lost, its joint state's position off by ``delta``."""
    def change(records):
        n = _set_point_number(records, middle_moving(records))
        k = _nth(records, 'joint_states', n)
        out = replace(records, k, position=records[k].message.position + delta)
        return drop(out, [of_kind(records, 'reference')[n]])
    return change


def lose_last_set_points(count=3, delta=1e-6):
    """Return a change: the last ``count`` set-points lost, the last joint state off."""
    def change(records):
        k = of_kind(records, 'joint_states')[-1]
        out = replace(records, k, position=records[k].message.position + delta)
        return drop(out, of_kind(records, 'reference')[-count:])
    return change


def lag_joint_states():
    """Return a change: each joint state carries the previous set-point's values."""
    def change(records):
        points, states = of_kind(records, 'reference'), of_kind(records, 'joint_states')
        out = list(records)
        for m in range(1, len(states)):
            previous = records[points[m - 1]].message
            out[states[m]] = out[states[m]].replaced(
                position=np.array([previous.position]), velocity=np.array([previous.velocity]))
        return out
    return change


def random_losses(seed):
    """Return a change losing 1 to 50 messages of LOSSES topics at random places (seeded)."""
    def change(records):
        rng = random.Random(seed)
        losable = [k for k, r in enumerate(records) if kind_of(r) in LOSSES]
        return drop(records, rng.sample(losable, rng.randint(1, 50)))
    return change


# --- file changes: metadata and storage -----------------------------------------------------

def metadata(edit):
    """Return a file change applying ``edit(info)`` to metadata.yaml's bag information."""
    def change(path):
        import yaml
        meta = path / 'metadata.yaml'
        data = yaml.safe_load(meta.read_text())
        edit(data['rosbag2_bagfile_information'])
        meta.write_text(yaml.safe_dump(data))
    return change


def _topic_count(info, kind, delta):
    for topic in info['topics_with_message_count']:
        if topic['topic_metadata']['name'].endswith('/' + kind):
            topic['message_count'] += delta


def truncate(keep):
    def change(path):
        storage = next(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        size = storage.stat().st_size
        with storage.open('r+b') as f:
            f.truncate(int(size * keep))
    return change


def _both(name, kind, change, verdict, problem='', item=0, **extra):
    return [Mutation(name, kind, base, change, verdict, problem, item=item, **extra)
            for base in BASES]


def _session(name, kind, change, verdict, problem='', item=0, **extra):
    return [Mutation(name, kind, SESSION, change, verdict, problem, item=item, **extra)]


def mutations():
    """Return every :class:`Mutation` of the suite."""
    m = []
    # --- right bags: what the node sends, with losses --------------------------------------
    m += _both('faithful', 'losses', lambda r: r, 'pass')
    for kind in ('reference', 'reference_velocity'):
        m += _both(f'one-lost-{kind}', 'losses', lose(kind), 'pass')
    m += _session('one-lost-velocity_command', 'losses', lose('velocity_command'), 'pass')
    m += _session('one-lost-joint_states', 'losses', lose('joint_states'), 'pass')
    for distance in (-30, -5, -1, 0, 1, 3, 10, 60):
        for kind in ('reference_velocity', 'velocity_command'):
            for base in (BASES if kind == 'reference_velocity' else (SESSION,)):
                # Right before its fix: the same tick on both, the value lost just before
                # its set-point, and on the session a value 60 set-points on.
                right = distance in (-1, 0) or (distance == 60 and base == SESSION)
                m.append(Mutation(f'lost-reference-and-{kind}-at-{distance:+d}', 'losses', base,
                                  lose_pair('reference', kind, distance), 'pass',
                                  item=0 if right else 10))
    for distance in (-1, 1):  # item 10's joint states: fixed with the rule of item 8
        m += _session(f'lost-joint_state-and-reference-at-{distance:+d}', 'losses',
                      lose_pair('joint_states', 'reference', distance), 'pass', item=8)
    m += _both('stall-both-streams-10', 'losses',
               lose_stretch(('reference', 'reference_velocity'), 10), 'pass')
    m += _session('stall-every-stream-12', 'losses', lose_stretch(
        ('reference', 'reference_velocity', 'joint_states', 'velocity_command'), 12), 'pass')
    m += _session('late-start-early-end', 'losses', lose_ends(
        {'reference': 3, 'reference_velocity': 7, 'joint_states': 1, 'velocity_command': 5,
         'car_state': 1},
        {'reference': 2, 'reference_velocity': 6, 'joint_states': 4, 'velocity_command': 1}),
        'pass')
    m += _session('one-lost-car_state', 'losses',
                  lambda r: drop(r, [car_state()(r)]), 'pass')
    m += _session('one-lost-joint_trajectory', 'losses',
                  lambda r: drop(r, [trajectory_of(4)(r)]), 'pass')
    m += _both('node-restarted', 'losses', restarted(), 'pass')
    m += _session('duplicate-journey-message', 'duplicates',
                  duplicate(lambda r: _journey(r, 4)), 'pass')
    # --- values of the set-points ----------------------------------------------------------
    m += _both('velocity+1e-6', 'values', nudge('velocity', 1e-6), 'fail',
               'velocity out of tolerance')
    m += _both('position+0.01', 'values', nudge('position', 0.01), 'fail',
               'position out of tolerance')
    m += _both('acceleration+1e-6', 'values', nudge('acceleration', 1e-6), 'fail',
               'acceleration out of tolerance')
    m += _both('distance+1e-6', 'values', nudge('distance', 1e-6), 'fail',
               'distance out of tolerance')
    m += _both('jerk-flipped', 'values', lambda r: replace(
        r, middle_moving(r, 0.1), jerk=-r[middle_moving(r, 0.1)].message.jerk or 1.0), 'fail',
        'jerk out of tolerance')
    m += _both('rest-velocity', 'values', change_field(rest_set_point, velocity=0.25), 'fail',
               'velocity out of tolerance')
    # --- stamps -------------------------------------------------------------------------------
    m += _both('stamp+1ns', 'stamps', shift_stamp(middle_moving, 1), 'fail',
               'header.stamp - journey start != time_from_start', item=2)
    m += _both('stamp-1ns', 'stamps', shift_stamp(middle_moving, -1), 'fail',
               'header.stamp - journey start != time_from_start', item=2)
    m += _both('time_from_start+1ns', 'stamps', shift_time_from_start(1), 'fail',
               'header.stamp - journey start != time_from_start', item=2)
    m += _both('stamp-and-time+5ms', 'stamps', lambda r: shift_time_from_start(
        5_000_000)(_shift_stamp(r, middle_moving(r), 5_000_000)), 'fail', 'out of tolerance')
    m += _both('stamps-swapped', 'order', swap_stamps(), 'fail', 'header.stamp')
    m += _both('set-points-swapped', 'order', swap_log_order(), 'fail', 'backwards')
    # --- duplicates -------------------------------------------------------------------------
    m += _both('duplicate-rest-set-point', 'duplicates', duplicate(rest_set_point),
               'fail', 'header.stamp', item=3)
    m += _both('duplicate-arrived-set-point', 'duplicates', duplicate(
        lambda r: rest_set_point(r, 1, last=True)), 'fail', 'header.stamp', item=3)
    m += _both('duplicate-moving-set-point', 'duplicates',
               duplicate(middle_moving), 'fail', 'time_from_start')
    m += _session('duplicate-joint-state', 'duplicates',
                  duplicate(moving_joint_state), 'fail', '/joint_states', item=8)
    # --- ids ----------------------------------------------------------------------------------
    m += _both('set-point-of-next-motion', 'ids', lambda r: replace(
        r, middle_moving(r), journey_id=r[middle_moving(r)].message.journey_id + 1), 'fail',
        'journey')
    m += _both('journey-id-0', 'ids', announce(2, journey_id=0), 'fail', 'journey_id 0')
    m += _both('unannounced', 'ids', unannounce(2), 'fail', 'no ~/journey message')
    # --- announcements ----------------------------------------------------------------------
    m += _both('condition', 'announcements', announce(1, condition='C'), 'fail', 'condition')
    m += _both('journey_time', 'announcements', announce(1, journey_time=1.0), 'fail',
               'journey_time')
    m += _both('peak_velocity', 'announcements', announce(1, peak_velocity=5.0), 'fail',
               'peak_velocity')
    m += _both('switch_times', 'announcements', announce(
        1, switch_times=np.array([0.25, 0.5])), 'fail', 'switch_times')
    m += _both('target_position', 'announcements', lambda r: announce(
        4, target_position=r[_journey(r, 4)].message.target_position + 0.1)(r), 'fail',
        'distance: expected')
    m += _both('max_acceleration', 'announcements', lambda r: announce(
        4, max_acceleration=r[_journey(r, 4)].message.max_acceleration - 0.1)(r), 'fail', '')
    # What check-bag cannot know: a limit that does not bind leaves the motion as it was.
    m += _both('max_velocity-not-binding', 'cannot know', announce(4, max_velocity=4.5), 'pass')
    m += _both('start_velocity', 'announcements', lambda r: announce(
        5 if r[_journey(r, 5)].message.kind == 3 else 4,
        start_velocity=1.0)(r), 'fail', '')
    m += _both('goal-as-journey', 'announcements', lambda r: announce(
        next(j for j in range(1, 10) if r[_journey(r, j)].message.kind == 2), kind=1)(r),
        'fail', 'goal_floor', item=5)
    m += _both('goal-floor-changed', 'announcements', lambda r: announce(
        next(j for j in range(1, 10) if r[_journey(r, j)].message.kind == 2),
        goal_floor='7')(r), 'fail', "'7'", item=5)
    m += _both('journey-with-goal-floor', 'announcements', announce(1, goal_floor='2'),
               'fail', 'goal_floor', item=5)
    m += _both('announced-stamp+1ns', 'announcements', lambda r: announce_stamp(
        next(j for j in range(1, 10) if r[_journey(r, j)].message.kind == 2), 1)(r),
        'fail', 'header.stamp - journey start != time_from_start', item=2)
    # --- continuity -------------------------------------------------------------------------
    m += _both('retarget-from-later', 'continuity', lambda r: delay_retarget(
        next(j for j in range(1, 10) if r[_journey(r, j)].message.kind == 3), 1_000_000)(r),
        'fail', 'but the reference at its start was')
    m += _both('journey-start-moved', 'continuity', lambda r: announce(
        2, start_position=r[_journey(r, 2)].message.start_position + 1.0)(r), 'fail',
        'start_position')
    # --- the velocity topics ----------------------------------------------------------------
    for base in BASES:  # failed on the session before the fix: its deliveries lag less
        m.append(Mutation('reference_velocity-lag-after-loss', 'outputs', base,
                          lag_after_loss('reference_velocity'), 'fail',
                          'differ from the velocity of their own set-point',
                          item=1 if base == GOLDEN else 0))
    m += _session('velocity_command-lag-after-loss', 'outputs',
                  lag_after_loss('velocity_command'), 'fail',
                  'differ from the velocity of their own set-point')
    m += _both('reference_velocity-lag-before-reference-loss', 'outputs',
               lag_before_reference_loss('reference_velocity'), 'fail',
               'differ from the velocity of their own set-point', item=1)
    for distance in (3, 15):
        m += _both(f'reference_velocity-off-near-loss-{distance}', 'outputs',
                   off_near_loss('reference_velocity', distance), 'fail',
                   'differ from the velocity of their own set-point', item=1)
    m += _both('reference_velocity-off-before-a-stall', 'outputs',
               off_before_stall('reference_velocity', 12), 'fail',
               'differ from the velocity of their own set-point')
    m += _session('velocity_command-off-near-loss-8', 'outputs',
                  off_near_loss('velocity_command', 8), 'fail',
                  'differ from the velocity of their own set-point', item=1)
    m += _both('reference_velocity+0.5', 'outputs', lambda r: replace(
        r, moving_value(r), data=r[moving_value(r)].message.data + 0.5), 'fail',
        'differ from the velocity of their own set-point')
    m += _both('reference_velocity-lag-1', 'outputs', lag_all('reference_velocity'), 'fail',
               'differ from the velocity of their own set-point')
    m += _session('velocity_command-lag-1', 'outputs', lag_all('velocity_command'), 'fail',
                  'differ from the velocity of their own set-point')
    m += _session('velocity_command+0.5', 'outputs', lambda r: replace(
        r, moving_command(r), data=r[moving_command(r)].message.data + 0.5), 'fail',
        'differ from the velocity of their own set-point')
    m += _session('velocity_command-two-elements', 'outputs', lambda r: replace(
        r, moving_command(r), data=np.array([1.0, 2.0])), 'fail', 'other than one element')
    # --- the other outputs ------------------------------------------------------------------
    m += _session('joint_state-position', 'outputs', lambda r: replace(
        r, moving_joint_state(r), position=r[moving_joint_state(r)].message.position + 1e-6),
        'fail', 'position differs')
    m += _session('joint_state-velocity', 'outputs', lambda r: replace(
        r, moving_joint_state(r), velocity=r[moving_joint_state(r)].message.velocity + 1e-6),
        'fail', 'velocity differs')
    m += _session('joint_state-stamp+1ns', 'outputs',
                  shift_stamp(moving_joint_state, 1), 'fail', '/joint_states')
    m += _session('joint_state-name', 'outputs', change_field(
        moving_joint_state, name=['car_7_joint']), 'fail', 'not naming')
    m += _session('joint_states-lag-1', 'outputs', lag_joint_states(), 'fail',
                  'differs from that of the set-point of its stamp')
    m += _session('joint_state-of-lost-set-point', 'outputs',
                  lose_set_point_change_joint_state(), 'fail', '/joint_states', item=8)
    m += _session('joint_state-after-the-end', 'outputs', lose_last_set_points(), 'fail',
                  '/joint_states', item=8)
    m += _session('trajectory-knot+1e-6', 'outputs', move_knot(2, 2, 1e-6), 'fail',
                  'quintic spline')
    m += _session('trajectory-last-knot-of-cut-motion+1m', 'outputs', move_knot(3, -1, 1.0),
                  'fail', 'knot', item=7)
    m += _session('trajectory-stamp', 'outputs', shift_stamp(trajectory_of(2), 1), 'fail',
                  'the start of no motion')
    m += _session('trajectory-joint-name', 'outputs', change_field(
        trajectory_of(2), joint_names=['car_7_joint']), 'fail', 'not naming')
    # --- the car state ----------------------------------------------------------------------
    m += _session('car_state-stopped-while-moving', 'car state', change_field(
        car_state(), motion_state=0), 'fail', 'motion_state', item=6)
    m += _session('car_state-velocity-0-while-moving', 'car state', change_field(
        car_state(), velocity=0.0), 'fail', 'velocity', item=6)
    m += _session('car_state-position+1m', 'car state', lambda r: replace(
        r, car_state()(r), position=r[car_state()(r)].message.position + 1.0), 'fail',
        'position', item=6)
    m += _session('car_state-current-floor', 'car state', change_field(
        car_state(False, 0.9), current_floor='10'), 'fail', 'current_floor', item=6)
    m += _session('car_state-next-stoppable-floor', 'car state', lambda r: replace(
        r, car_state()(r), next_stoppable_floor='B1' if r[car_state()(r)].message.motion_state
        == 1 else '5'), 'fail', 'next_stoppable_floor', item=6)  # a floor behind the car
    m += _session('car_state-destination-floor', 'car state', change_field(
        car_state(), destination_floor='10'), 'fail', 'destination_floor', item=6)
    # --- the door ---------------------------------------------------------------------------
    m += _session('door-open-while-moving', 'door', change_field(car_state(), door_state=2),
                  'fail', 'door is not CLOSED')
    m += _session('door-closing-as-the-car-starts', 'door', change_field(
        door_transition(0, then=1), door_state=3), 'fail', 'door is not CLOSED')
    m += _session('door-unknown-state', 'door', change_field(car_state(False), door_state=7),
                  'fail', 'door_state')
    m += _session('car_state-stamp-backwards', 'door', lambda r: _shift_stamp(
        r, car_state()(r), -2_000_000_000), 'fail', 'backwards')
    # --- a second node ----------------------------------------------------------------------
    m += _both('other-node-set-point-at-rest', 'second node', interleave_other_node(), 'fail',
               're-home', item=4)
    m += _both('other-node-journey', 'second node', interleave_other_journey(1), 'fail', '')
    # --- metadata and storage ---------------------------------------------------------------
    m += _both('metadata-total+1', 'metadata', lambda r: r, 'fail', 'message_count',
               files=metadata(lambda info: info.update(message_count=info['message_count'] + 1)),
               item=9)
    m += _both('metadata-topic-1', 'metadata', lambda r: r, 'fail', 'declares',
               files=metadata(lambda info: _topic_count(info, 'reference', -1)), item=9)
    m += _both('metadata-topic+1', 'metadata', lambda r: r, 'fail', 'declares',
               files=metadata(lambda info: _topic_count(info, 'reference', 1)))
    m += _both('metadata-duration', 'metadata', lambda r: r, 'fail', 'duration',
               files=metadata(lambda info: info['duration'].update(
                   nanoseconds=info['duration']['nanoseconds'] + 1)), item=9)
    m += _both('metadata-total+1-allowed-cut', 'metadata', lambda r: r, 'cut',
               files=metadata(lambda info: info.update(message_count=info['message_count'] + 1)),
               options={'allow_cut': True}, item=9)
    m += _both('truncated-storage', 'truncation', lambda r: r, 'fail', 'truncated',
               files=truncate(0.6))
    return m


def four_jerk_mutations():
    """Return the four-jerk session's mutations (issue 24): it passes, a jerk or b changed fails.

    Journey 1 is a ~/plan_journey journey (its case decided by j1..j4 and b), 2 a goal, 4 a
    re-target (a reversal), 6 a cancel, 8 a stop: each changed field makes another motion,
    but j1 of the cancel and the stop, which only brake (the bag cannot tell it).
    """
    def journey_field(motion, name, factor):
        return lambda r: announce(motion, **{
            name: getattr(r[_journey(r, motion)].message, name) * factor})(r)

    def four(name, kind, change, verdict, problem=''):
        return Mutation(name, kind, FOUR_JERKS, change, verdict, problem)

    m = [four('faithful', 'losses', lambda r: r, 'pass'),
         four('one-lost-reference', 'losses', lose('reference'), 'pass'),
         four('velocity+1e-6', 'values', nudge('velocity', 1e-6), 'fail',
              'velocity out of tolerance')]
    for motion in (1, 2, 4, 6, 8):
        for name in ('jerk_start', 'jerk_end_accel', 'jerk_start_decel', 'jerk_stop',
                     'max_deceleration'):
            # What check-bag cannot know: the cancel and the stop only brake, never with j1.
            unused = name == 'jerk_start' and motion in (6, 8)
            m.append(four(f'{name}-of-{motion}-x0.9', 'cannot know' if unused else 'four jerks',
                          journey_field(motion, name, 0.9), 'pass' if unused else 'fail',
                          '' if unused else f'journey {motion}'))
    m.append(four('jerk_stop-0', 'four jerks', announce(1, jerk_stop=0.0), 'fail',
                  'jerk_stop must be > 0'))
    m.append(four('as-one-jerk', 'four jerks', lambda r: announce(1, **{
        name: r[_journey(r, 1)].message.max_jerk for name in
        ('jerk_start', 'jerk_end_accel', 'jerk_start_decel', 'jerk_stop')})(r), 'fail',
        'journey 1'))
    return m


def loss_patterns(count):
    """Return ``count`` random loss patterns per base: right bags, each must pass."""
    return [Mutation(f'random-losses-{seed}', 'losses', base, random_losses(seed), 'pass',
                     item=10) for base in BASES for seed in range(count)]
