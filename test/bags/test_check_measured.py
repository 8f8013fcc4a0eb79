"""check-bag's report of the measured car, on the golden bag with a measured car added.

The golden bag (test/golden/) holds nine motions of a real node: journeys with rest after
them, a goal re-targeted behind the car, a cancel, a stop. The copy here adds /joint_states
at every set-point's stamp: during motion k the car lags the reference by LAG_M[k] (its
reference rebuilt here from the motion's announcement with the library), at rest after it
it stands LEVEL_M[k] above the target. The report must give, per motion, the tracking error
and level those offsets make (computed here, exactly), and --max-tracking-error must pass
at the worst of them and fail one ulp below it.
"""

import io
import re
import types

from lift_kinematics import cli
from lift_kinematics.bags import typestore as bag_types
from lift_kinematics.ros import topics
from lift_kinematics.car.announcement import KIND_NAMES, rebuild
from lift_kinematics.bags.check import check_bag
from lift_kinematics.bags.read import num
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics.plan.move import MotionState
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from support.constants import GOLDEN, NS

NODE = topics.DEFAULT_NODE
JOINT = topics.DEFAULT_JOINT_NAME
MEASURED = topics.MEASURED_TOPIC
JOINT_STATE = topics.JOINT_STATE_TYPE
# m: the measured car's lag behind motion k (1-based) and its height above the target at
# rest after it; distinct per motion, so a state judged against the wrong motion shows.
LAG_M = {k: 0.001 * k + 0.002 for k in range(1, 10)}
LEVEL_M = {k: 0.0001 * k for k in range(1, 10)}


class Motion:
    """One announced motion of the golden bag, rebuilt with the library."""

    def __init__(self, message):
        self.id = int(message.journey_id)
        self.start_ns = message.header.stamp.sec * NS + message.header.stamp.nanosec
        start = MotionState(message.start_position, message.start_velocity,
                            message.start_acceleration)
        self.planned = rebuild(KIND_NAMES[message.kind], start, message.target_position,
                               message.distance, LiftLimits(message.max_velocity,
                                                            message.max_acceleration,
                                                            message.max_jerk))
        self.target = float(message.target_position)
        self.end_ns = self.start_ns + round(self.planned.duration * NS)

    def reference(self, t_ns):
        """Return the reference position (m) at stamp ``t_ns``."""
        return float(self.planned.sample((t_ns - self.start_ns) / NS).position)


def read_golden():
    """Return the golden bag's motions (by start) and its set-points' (stamp, log time)."""
    motions = {}
    set_points = []
    with AnyReader([GOLDEN]) as reader:
        for connection, log_ns, raw in reader.messages():
            if connection.topic == f'{NODE}/journey':
                motion = Motion(reader.deserialize(raw, connection.msgtype))
                motions[motion.id, motion.start_ns] = motion
            elif connection.topic == f'{NODE}/reference':
                stamp = reader.deserialize(raw, connection.msgtype).header.stamp
                set_points.append((stamp.sec * NS + stamp.nanosec, log_ns))
    return sorted(motions.values(), key=lambda m: m.start_ns), set_points


MOTIONS, SET_POINTS = read_golden()


def measured_position(t_ns):
    """Return the measured car at stamp ``t_ns`` (m): see the module docstring.

    Before the first motion it rests where the first one starts.
    """
    started = [m for m in MOTIONS if m.start_ns <= t_ns]
    if not started:
        return MOTIONS[0].reference(MOTIONS[0].start_ns)
    motion = started[-1]
    if t_ns <= motion.end_ns:
        return motion.reference(t_ns) - LAG_M[motion.id]
    return motion.target + LEVEL_M[motion.id]


def expected_figures():
    """Return {motion id: (tracking error m, level m or None)} of the measured car.

    Motion k's states: from its start while no later motion has started, to its arrival;
    at rest after it: those past its arrival before the next motion (the level of the last).
    """
    figures = {}
    stamps = np.array([t for t, _ in SET_POINTS])
    for motion, following in zip(MOTIONS, MOTIONS[1:] + [None]):
        next_ns = following.start_ns if following is not None else np.inf
        during = [t for t in stamps if motion.start_ns <= t < next_ns and t <= motion.end_ns]
        after = [t for t in stamps if motion.end_ns < t < next_ns]
        tracking = max(abs(measured_position(t) - motion.reference(t)) for t in during)
        level = abs(measured_position(after[-1]) - motion.target) if after else None
        figures[motion.id] = (tracking, level)
    return figures


def write_measured_bag(path, storage='mcap', measured=True):
    """Copy the golden bag to ``path``, adding the measured car (if ``measured``)."""
    store = bag_types.installed_typestore()
    joint_state = store.types[JOINT_STATE]
    header = store.types['std_msgs/msg/Header']
    time = store.types['builtin_interfaces/msg/Time']
    with AnyReader([GOLDEN]) as reader, Writer(
            path, version=9, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        connections = {c.id: writer.add_connection(
            c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
            offered_qos_profiles=c.ext.offered_qos_profiles) for c in reader.connections}
        for connection, log_ns, raw in reader.messages():
            writer.write(connections[connection.id], log_ns, raw)
        if measured:
            added = writer.add_connection(MEASURED, JOINT_STATE, typestore=store)
            for t_ns, log_ns in SET_POINTS:
                message = joint_state(
                    header=header(stamp=time(sec=t_ns // NS, nanosec=t_ns % NS), frame_id=''),
                    name=['other_joint', JOINT],
                    position=np.array([-1.0, measured_position(t_ns)]), velocity=np.zeros(2),
                    effort=np.zeros(0))
                writer.write(added, log_ns + 1, store.serialize_cdr(message, JOINT_STATE))
    return path


@pytest.fixture(scope='module')
def measured_bag(tmp_path_factory):
    return write_measured_bag(tmp_path_factory.mktemp('measured') / 'bag')


def options(**overrides):
    """Check-bag options as the command line's defaults, with ``overrides``."""
    args = cli.build_parser().parse_args(['check-bag', 'BAG'])
    return types.SimpleNamespace(**{**vars(args), **overrides})


def reported(text):
    """Return {motion id: (tracking mm text, level mm text or None)} of a report."""
    figures = {}
    for line in text.splitlines():
        found = re.match(r'    journey (\d+)( \(.*?\))?: tracking error (\S+) mm over \d+ instant',
                         line)
        if found:
            level = re.search(r'; level (\S+) mm at rest after', line)
            figures[int(found[1])] = (found[3], level[1] if level else None)
    return figures


def test_golden_motions_are_nine():
    """The premise: nine motions, some with rest after them, some cut short."""
    assert [m.id for m in MOTIONS] == list(range(1, 10))
    levels = [level for _, level in expected_figures().values()]
    assert 0 < sum(level is None for level in levels) < len(levels)


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_report_gives_each_motions_tracking_error_and_level(tmp_path, storage):
    bag = write_measured_bag(tmp_path / 'bag', storage)
    report = check_bag(bag, options())
    text = report.text()
    assert not report.problems, text
    assert f'  {MEASURED} [{JOINT_STATE}] {len(SET_POINTS)} msgs: the measured car' in text
    # Rounded to the um (what a measured car's error means), stamps in s to the ms.
    want = {k: (f'{tracking * 1e3:.3f}', None if level is None else f'{level * 1e3:.3f}')
            for k, (tracking, level) in expected_figures().items()}
    assert reported(text) == want
    # ~ the offsets: the lags, the heights (to rounding of the reference's ~10 m positions)
    for k, (tracking, level) in expected_figures().items():
        assert tracking == pytest.approx(LAG_M[k], abs=1e-14)
        assert level is None or level == pytest.approx(LEVEL_M[k], abs=1e-14)
    worst = max(expected_figures().items(), key=lambda item: item[1][0])
    assert f'  measured car: worst tracking error {worst[1][0] * 1e3:.3f} mm (journey ' \
        f'{worst[0]} (stop))' in text
    metres = r'-?\d+\.\d{6} m'
    assert re.search(rf'\(at \d+\.\d{{3}} s: measured {metres}, reference {metres}\); level '
                     rf'\d+\.\d{{3}} mm at rest after \(\d+ state\(s\), the last at '
                     rf'\d+\.\d{{3}} s: measured {metres}, target {metres}\)', text), text


def run_cli(*argv):
    """Run ``lift-kinematics check-bag`` in process; return (exit status, output)."""
    out = io.StringIO()
    status = cli.main(['check-bag', *map(str, argv)], out=out)
    return status, out.getvalue()


def test_max_tracking_error_passes_at_the_worst_and_fails_an_ulp_below(measured_bag):
    figures = expected_figures()
    worst = max(tracking for tracking, _ in figures.values())
    status, text = run_cli(measured_bag, '--max-tracking-error', repr(worst))
    assert status == 0, text
    below = np.nextafter(worst, 0.0)
    status, text = run_cli(measured_bag, '--max-tracking-error', repr(float(below)))
    assert status == 1
    (worst_id,) = [k for k, (tracking, _) in figures.items() if tracking == worst]
    problems = [line for line in text.splitlines() if 'exceeds --max-tracking-error' in line]
    assert len(problems) == 1, text
    assert problems[0].startswith(
        f"  - journey {worst_id} (stop): the measured car's tracking error {num(worst * 1e3)} "
        f'mm exceeds --max-tracking-error {num(below * 1e3)} mm (at ')


def test_without_measured_states_it_reports_nothing_unless_asked(tmp_path):
    bag = write_measured_bag(tmp_path / 'bag', measured=False)
    status, text = run_cli(bag)
    assert status == 0 and 'measured car' not in text, text
    status, text = run_cli(bag, '--max-tracking-error', '0.02')
    assert status == 1
    assert "--max-tracking-error is given, but the bag has no measured car's joint states " \
        '(--joint-states names their topic)' in text
    # Another topic name: the bag's /joint_states is then not the measured car.
    status, text = run_cli(bag, '--joint-states', '/other/joint_states')
    assert status == 0 and 'the measured car' not in text


def test_measured_states_of_another_joint_are_skipped(measured_bag):
    status, text = run_cli(measured_bag, '--joint-name', 'nobody', '--max-tracking-error', '1')
    assert status == 1
    assert f"  {MEASURED}: {len(SET_POINTS)} message(s) without a position of 'nobody' " \
        'skipped' in text
    assert f"--max-tracking-error is given, but {MEASURED} has no state of joint " \
        "'nobody'" in text


@pytest.mark.parametrize('argv, says', [
    (['--max-tracking-error', '0'], 'must be finite and > 0'),
    (['--max-tracking-error', 'nan'], 'must be finite and > 0'),
    (['--joint-states', 'joint states'], 'not a topic name'),
])
def test_bad_options_exit_2(capsys, argv, says):
    with pytest.raises(SystemExit) as exited:
        cli.main(['check-bag', 'BAG', *argv])
    assert exited.value.code == 2
    assert says in capsys.readouterr().err


def test_record_refuses_the_nodes_own_topic(capsys, tmp_path):
    with pytest.raises(SystemExit) as exited:
        cli.main(['record', str(tmp_path / 'bag'), '--joint-states', f'{NODE}/joint_states'])
    assert exited.value.code == 2
    assert capsys.readouterr().err == (
        f'lift-kinematics record: error: --joint-states {NODE}/joint_states is a topic of the '
        f"node {NODE}, recorded anyway: give the measured car's (e.g. {MEASURED})\n")
    assert not (tmp_path / 'bag').exists()


def test_a_simulator_reset_starts_an_epoch():
    """Two motions at the same stamps, one before and one after a reset (stamps go back).

    Each is judged against its own epoch's states only: 2 mm and 5 mm behind.
    """
    from lift_kinematics.bags.check_measured import check_measured
    from lift_kinematics.bags.read import Report
    limits = LiftLimits(2.5, 1.0, 2.0)
    start_ns = 1 * NS
    motions, messages, log_ns = {}, [], []
    for number, lag in ((1, 0.002), (2, 0.005)):
        planned = rebuild('journey', MotionState(0.0, 0.0, 0.0), 8.0, 8.0, limits)
        epoch_log_ns = number * 100 * NS  # the second epoch is logged 100 s later
        motions[number, start_ns] = types.SimpleNamespace(
            id=number, kind='journey', stamp_ns=start_ns, log_ns=epoch_log_ns + start_ns,
            planned=planned, message=types.SimpleNamespace(goal_floor='', target_position=8.0))
        for t_ns in range(0, 8 * NS, NS // 100):  # from 0: the reset sends the stamps back
            t_s = max(t_ns - start_ns, 0) / NS
            stamp = types.SimpleNamespace(sec=t_ns // NS, nanosec=t_ns % NS)
            messages.append(types.SimpleNamespace(
                header=types.SimpleNamespace(stamp=stamp), name=[JOINT],
                position=[float(planned.sample(t_s).position) - lag]))
            log_ns.append(epoch_log_ns + t_ns)
    topic = types.SimpleNamespace(name=MEASURED, messages=messages, log_ns=log_ns)
    report = Report()
    check_measured(motions, topic, JOINT, None, report)
    text = '\n'.join(report.lines)
    assert f'{len(messages)} state(s) in 2 epoch(s)' in text
    figures = reported(text)
    assert figures.keys() == {1, 2}
    assert float(figures[1][0]) == pytest.approx(2.0, abs=1e-9)
    assert float(figures[2][0]) == pytest.approx(5.0, abs=1e-9)
