"""The ``lift-kinematics`` command: plan, sample, plot and tabulate ideal lift journeys.

    lift-kinematics plan 8 -v 2.5 -a 1 -j 2 [--json]
    lift-kinematics sample 8 --period 0.01 [-o journey.csv]
    lift-kinematics plot 8 -o journey.png
    lift-kinematics table --interfloor-height 3.5 --floors 10 --start-delay 0.3 [--json]
    lift-kinematics table --config config/lift_kinematics.yaml --advance-opening 0.5

    lift-kinematics record BAG [--storage mcap|sqlite3] [--duration S] [--joint-states TOPIC]
    lift-kinematics check-bag BAG [--max-tracking-error M]
    lift-kinematics reindex BAG

The bag commands load their modules (:mod:`lift_kinematics.bags.record`,
:mod:`lift_kinematics.bags.check`, :mod:`lift_kinematics.bags.reindex`) only when run, so the
others never import rclpy or rosbags. Bad arguments print an error line on stderr (after
argparse's usage line for a malformed command line) and exit with status 2; ``check-bag``
exits 1 for a bag that fails or cannot be read, 3 for a cut recording whose checks all
passed, and ``reindex`` 1 for a bag it cannot read. Nothing prints a traceback.
"""

import argparse
import json
import sys

import numpy as np

from lift_kinematics.plan import defaults
from lift_kinematics.plan.door_times import check_door_time
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.ros.topics import (
    DEFAULT_JOINT_NAME, DEFAULT_MAX_GAP, DEFAULT_NODE, DEFAULT_STORAGE, DEFAULT_TOLERANCE,
    MEASURED_TOPIC, STORAGES, TOPIC_TYPES)
from lift_kinematics.plan.traffic import flight_time_table

CONDITION_NAMES = {
    'A': 'full speed reached',
    'B': 'full acceleration reached, not full speed',
    'C': 'neither full speed nor full acceleration reached',
}


# Highest --dpi of plot: the figure is 8 x 9 inches, so 1200 dpi is a 9600 x 10800 image.
MAX_DPI = 1200


class CommandError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


def _add_limit_arguments(parser):
    """Add -v/-a/-j (the paper's v, a, j) with the library defaults."""
    parser.add_argument('-v', '--max-velocity', type=float, default=defaults.MAX_VELOCITY,
                        metavar='V', help='v, maximum velocity in m/s (default %(default)s)')
    parser.add_argument('-a', '--max-acceleration', type=float,
                        default=defaults.MAX_ACCELERATION, metavar='A',
                        help='a, maximum acceleration in m/s^2 (default %(default)s)')
    parser.add_argument('-j', '--max-jerk', type=float, default=defaults.MAX_JERK, metavar='J',
                        help='j, maximum jerk in m/s^3 (default %(default)s)')


def _limits(args):
    """Build LiftLimits from parsed -v/-a/-j."""
    return LiftLimits(args.max_velocity, args.max_acceleration, args.max_jerk)


def _journey_arguments(parser):
    """Add the journey distance and the limits to a sub-command."""
    parser.add_argument('distance', type=float,
                        help='d, travel distance in m (negative: downward journey)')
    _add_limit_arguments(parser)


def _journey(args):
    """Plan the journey the arguments describe."""
    return plan_journey(args.distance, _limits(args))


def journey_summary(journey):
    """Return a JSON-ready dict of a journey's condition, times and peaks (SI units)."""
    limits = journey.limits
    return {
        'distance': journey.distance,
        'max_velocity': limits.max_velocity,
        'max_acceleration': limits.max_acceleration,
        'max_jerk': limits.max_jerk,
        'condition': journey.condition,
        'switch_times': journey.switch_times.tolist(),
        'journey_time': journey.duration,
        'peak_velocity': journey.peak_velocity,
        'peak_acceleration': journey.peak_acceleration,
    }


def command_plan(args, out):
    """Print the condition, switch times, duration and peaks of one journey."""
    journey = _journey(args)
    summary = journey_summary(journey)
    if args.json:
        json.dump(summary, out, indent=2)
        out.write('\n')
        return
    switch = '  '.join(f't{i}={t:.6g}' for i, t in enumerate(summary['switch_times'], 1))
    out.write(f"distance:          {journey.distance:.6g} m\n"
              f"limits:            v={summary['max_velocity']:.6g} m/s  "
              f"a={summary['max_acceleration']:.6g} m/s^2  j={summary['max_jerk']:.6g} m/s^3\n"
              f"condition:         {journey.condition} ({CONDITION_NAMES[journey.condition]})\n"
              f"switch times (s):  {switch}\n"
              f"journey time:      {journey.duration:.6g} s\n"
              f"peak velocity:     {journey.peak_velocity:.6g} m/s\n"
              f"peak acceleration: {journey.peak_acceleration:.6g} m/s^2\n")


def _uniform_sample(args):
    """Plan the journey and sample it on the requested period, within the sample cap."""
    journey = _journey(args)
    return journey, journey.sample_uniform(args.period, max_samples=args.max_samples)


def command_sample(args, out):
    """Write t,J,A,V,D as CSV at full float64 precision."""
    _, sample = _uniform_sample(args)
    table = np.column_stack(sample)
    if args.output is None:
        np.savetxt(out, table, fmt='%.17g', delimiter=',', header='t,J,A,V,D', comments='')
        return
    np.savetxt(args.output, table, fmt='%.17g', delimiter=',', header='t,J,A,V,D', comments='')
    out.write(f'wrote {table.shape[0]} samples to {args.output}\n')


def command_plot(args, out):
    """Draw J, A, V and D against time with the phase boundaries marked (the paper's Fig. 3)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    if not 1 <= args.dpi <= MAX_DPI:
        raise CommandError(f'--dpi must be 1 to {MAX_DPI}, got {args.dpi}')
    journey, sample = _uniform_sample(args)
    rows = [('J(t)', 'm/s³', sample.jerk), ('A(t)', 'm/s²', sample.acceleration),
            ('V(t)', 'm/s', sample.velocity), ('D(t)', 'm', sample.position)]
    figure, axes = plt.subplots(len(rows), 1, sharex=True, figsize=(8, 9))
    for axis, (label, unit, values) in zip(axes, rows):
        axis.plot(sample.time, values, drawstyle='steps-post' if label == 'J(t)' else 'default')
        axis.set_ylabel(f'{label} [{unit}]')
        axis.grid(True, alpha=0.3)
        for number, switch_time in enumerate(journey.switch_times, 1):
            axis.axvline(switch_time, color='grey', linestyle='--', linewidth=0.8)
            if axis is axes[0]:
                axis.annotate(f't{number}', (switch_time, 1.0), xycoords=('data', 'axes fraction'),
                              ha='center', va='bottom', fontsize=8)
    axes[-1].set_xlabel('t [s]')
    limits = journey.limits
    figure.suptitle(f'd={journey.distance:g} m, v={limits.max_velocity:g} m/s, '
                    f'a={limits.max_acceleration:g} m/s², j={limits.max_jerk:g} m/s³: '
                    f'condition {journey.condition}, journey {journey.duration:.4g} s')
    figure.savefig(args.output, dpi=args.dpi)
    plt.close(figure)
    out.write(f'wrote {args.output}\n')


def config_parameters(path):
    """Return the ``ros__parameters`` block of a node parameter file that has floor_heights.

    The file is the node's YAML (``/**: ros__parameters: floor_heights: [...]``, or a block
    keyed by a node's name); the first block with ``floor_heights`` is the one read.

    :raises CommandError: when the file cannot be read or parsed, or has no floor_heights
    """
    import yaml  # only this option reads YAML

    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise CommandError(f'cannot read --config {path}: {error}') from None
    blocks = document.values() if isinstance(document, dict) else ()
    found = [block['ros__parameters'] for block in blocks
             if isinstance(block, dict) and isinstance(block.get('ros__parameters'), dict)
             and 'floor_heights' in block['ros__parameters']]
    if not found:
        raise CommandError(f'--config {path} has no floor_heights under ros__parameters '
                           '(the floors of the building: give them there, or use --levels)')
    return found[0]


def config_floor_heights(parameters, path):
    """Return the floor heights (m) of a node's parameters (``floor_heights``).

    With ``floor_names`` too, the two must be of the same length.

    :param parameters: the block :func:`config_parameters` returned from ``path``
    :raises CommandError: for floor_heights that are not a list of numbers
    """
    heights, names = parameters['floor_heights'], parameters.get('floor_names')
    if not isinstance(heights, list) or not all(
            isinstance(h, (int, float)) and not isinstance(h, bool) for h in heights):
        raise CommandError(f'--config {path}: floor_heights must be a list of numbers (m), '
                           f'got {heights!r}')
    if names is not None and (not isinstance(names, list) or len(names) != len(heights)):
        raise CommandError(f'--config {path}: floor_names and floor_heights must be lists of '
                           'the same length')
    return [float(height) for height in heights]


def config_door_times(parameters, path):
    """Return (door_close_time, door_open_time) in s of a node's parameters.

    Each is the file's value where it has one, else the node's default
    (:data:`lift_kinematics.plan.defaults.DOOR_CLOSE_TIME`, ``DOOR_OPEN_TIME``).

    :raises CommandError: for a value that is not a door time (see
        :func:`lift_kinematics.plan.door_times.check_door_time`)
    """
    times = []
    for name, default in (('door_close_time', defaults.DOOR_CLOSE_TIME),
                          ('door_open_time', defaults.DOOR_OPEN_TIME)):
        try:
            times.append(check_door_time(name, parameters.get(name, default)))
        except (TypeError, ValueError) as error:
            raise CommandError(f'--config {path}: {error}') from None
    return tuple(times)


def command_table(args, out):
    """Print the flight-time and performance-time table for 1..N floor runs.

    The door times of the performance time: --door-close / --door-open where given, else with
    --config the node's door_close_time / door_open_time, else 0 (the flight time alone).
    """
    levels, door_close, door_open = args.levels, 0.0, 0.0
    if args.config is not None:
        parameters = config_parameters(args.config)
        levels = config_floor_heights(parameters, args.config)
        door_close, door_open = config_door_times(parameters, args.config)
    door_close = door_close if args.door_close is None else args.door_close
    door_open = door_open if args.door_open is None else args.door_open
    rows = flight_time_table(_limits(args), floor_levels=levels,
                             interfloor_height=args.interfloor_height, floors=args.floors,
                             start_delay=args.start_delay, door_close=door_close,
                             door_open=door_open, advance_opening=args.advance_opening)
    if args.json:
        json.dump([row._asdict() for row in rows], out, indent=2)
        out.write('\n')
        return
    out.write(f'{"floors":>6} {"distance_m":>11} {"time_s":>9} {"min_s":>9} {"max_s":>9} '
              f'{"condition":>9} {"peak_v_m/s":>10} {"perf_s":>9}\n')
    for row in rows:
        out.write(f'{row.floors:>6} {row.distance:>11.4f} {row.journey_time:>9.4f} '
                  f'{row.shortest_time:>9.4f} {row.longest_time:>9.4f} {row.condition:>9} '
                  f'{row.peak_velocity:>10.4f} {row.performance_time:>9.4f}\n')


def _positive(text):
    """Parse a finite float > 0 for argparse."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not np.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f'must be finite and > 0, got {text!r}')
    return value


def _absolute_name(text, what, example):
    """Return ``text`` as an absolute ROS name (``/a/b``); ArgumentTypeError if it is none."""
    name = '/' + text.strip('/')
    parts = name[1:].split('/')
    if not all(p and (p[0].isalpha() or p[0] == '_') and p.replace('_', '').isalnum()
               for p in parts):
        raise argparse.ArgumentTypeError(f'not a {what}: {text!r} (e.g. {example})')
    return name


def _node_name(text):
    """Parse a fully qualified node name (``/ns/name``) for argparse."""
    return _absolute_name(text, 'node name', DEFAULT_NODE)


def _topic_name(text):
    """Parse an absolute topic name (``/ns/topic``) for argparse."""
    return _absolute_name(text, 'topic name', MEASURED_TOPIC)


def command_record(args, out):
    """Record a node's topics into a bag until --duration or SIGINT/SIGTERM.

    The recorder reports on stdout itself (``out`` is the CLI's, unused here).
    """
    if args.joint_states in (f'{args.node}/{kind}' for kind in TOPIC_TYPES):
        raise CommandError(f'--joint-states {args.joint_states} is a topic of the node '
                           f'{args.node}, recorded anyway: give the measured car\'s (e.g. '
                           f'{MEASURED_TOPIC})')
    from lift_kinematics.bags import record  # imports rclpy and rosbags: only when recording
    return record.record(args.output, storage=args.storage, duration=args.duration,
                         node=args.node, joint_states=args.joint_states)


def command_check_bag(args, out):
    """Check a bag; write the report, return 0 only if it passes."""
    from lift_kinematics.bags.check import check_bag  # imports rosbags: only when checking
    report = check_bag(args.bag, args)
    out.write(report.text() + '\n')
    if report.problems:
        return 1
    return 3 if report.cut else 0


def command_reindex(args, out):
    """Rebuild a bag's metadata.yaml from its storage file; say whether it was cut."""
    from lift_kinematics.bags.reindex import reindex  # imports rosbags: only when reindexing
    from lift_kinematics.bags.typestore import BagError
    try:
        cut, count, duration = reindex(args.bag)
    except BagError as error:
        print(f'reindex: {error}', file=sys.stderr)
        return 1
    out.write(f'reindex: {args.bag}: metadata.yaml rebuilt, {count} messages over '
              f'{duration:.3f} s; ' + (
                  'the recording was cut (its recorder did not close the bag): check-bag '
                  'checks what it holds and exits 3 if all of that passes\n' if cut else
                  'the recording was complete\n'))
    return 0


def _add_bag_commands(subparsers):
    """Add the ``record``, ``check-bag`` and ``reindex`` sub-commands (modules load when run)."""
    record = subparsers.add_parser(
        'record', help='record a lift_kinematics node\'s topics into a rosbag2 bag',
        description='Record NODE/reference, NODE/reference_velocity, NODE/journey, '
                    'NODE/car_state (with the door) and the standard outputs '
                    'NODE/joint_states, NODE/velocity_command and NODE/joint_trajectory (where '
                    'the node publishes them), and with --joint-states the measured car, '
                    'into a new rosbag2 '
                    'bag directory OUTPUT until --duration elapses or SIGINT/SIGTERM; the bag '
                    'is closed cleanly either way (exit 0).')
    record.add_argument('output', metavar='OUTPUT', help='bag directory to create (must not '
                        'exist)')
    record.add_argument('--storage', choices=STORAGES, default=DEFAULT_STORAGE,
                        help=f'storage plugin (default {DEFAULT_STORAGE})')
    record.add_argument('--duration', type=_positive, metavar='S',
                        help='stop after S seconds (default: until SIGINT/SIGTERM)')
    record.add_argument('--node', type=_node_name, default=DEFAULT_NODE,
                        help=f'fully qualified name of the node (default {DEFAULT_NODE}; '
                             'e.g. /car_2/lift_kinematics for a node in namespace /car_2)')
    record.add_argument('--joint-states', type=_topic_name, metavar='TOPIC',
                        help='also record the measured car\'s sensor_msgs/JointState on TOPIC '
                             f'(e.g. {MEASURED_TOPIC} of lift_sim_node or '
                             'joint_state_broadcaster), for check-bag\'s tracking report')
    record.set_defaults(handler=command_record)

    check = subparsers.add_parser(
        'check-bag', help='check a recorded bag against the closed-form kinematics',
        description='Check every announced motion (journey, goal, re-target, cancel, stop) '
                    'and set-point in a rosbag2 bag (mcap or sqlite3, directory or storage '
                    'file) against the library, the standard outputs against the '
                    'set-points, and (where the bag has NODE/car_state) that no set-point '
                    'moves while the door is not CLOSED; where the bag has the measured '
                    'car (--joint-states), its tracking error and levelling per motion are '
                    'reported. Exit 0 only if all is '
                    'within tolerance; 1 otherwise, with a report of what failed; 3 if all '
                    'passed but the recording was cut (see reindex).')
    check.add_argument('bag', metavar='BAG', help='bag directory (or its .mcap/.db3 file)')
    check.add_argument('--tolerance', type=_positive, default=DEFAULT_TOLERANCE,
                       help='largest accepted absolute error of any quantity, SI units '
                            f'(default {DEFAULT_TOLERANCE:g})')
    check.add_argument('--max-gap', type=_positive, default=DEFAULT_MAX_GAP, metavar='S',
                       help='largest accepted time beyond the stream\'s own period (taken '
                            'from the steps around it) between consecutive set-points by '
                            'header stamp; longer steps in log time are reported, not failed '
                            f'(default {DEFAULT_MAX_GAP:g} s)')
    check.add_argument('--node', type=_node_name, default=None,
                       help='check only this node\'s topics (default: every node found)')
    check.add_argument('--joint-name', default=DEFAULT_JOINT_NAME, metavar='NAME',
                       help='the node\'s joint_name parameter, the joint ~/joint_states and '
                            '~/joint_trajectory must name (default %(default)s)')
    check.add_argument('--joint-states', type=_topic_name, default=MEASURED_TOPIC,
                       metavar='TOPIC',
                       help='the measured car\'s sensor_msgs/JointState topic: where the bag '
                            'has it, each motion\'s tracking error (worst |measured - '
                            'reference|) and level at rest after it are reported, in mm '
                            '(default %(default)s)')
    check.add_argument('--max-tracking-error', type=_positive, metavar='M',
                       help='fail a motion whose measured tracking error exceeds M (m), and '
                            'a bag without measured states (default: reported, never failed)')
    check.add_argument('--allow-no-journey', action='store_true',
                       help='pass a bag in which no set-point belongs to a journey (e.g. an '
                            'idle node); the rest state is still checked')
    check.add_argument('--allow-cut', action='store_true',
                       help='check a bag whose metadata and storage disagree (a file cut '
                            'short, a copy of part of one) as a cut recording: what the '
                            'storage holds is checked, the disagreement reported, exit 3 if '
                            'all else passes (default: the disagreement fails the bag)')
    check.set_defaults(handler=command_check_bag)

    reindex = subparsers.add_parser(
        'reindex', help='rebuild metadata.yaml of a bag whose recorder did not close it',
        description='Like ros2 bag reindex: finish the storage file of bag directory BAG '
                    '(an mcap file cut by a kill gets its closing records; sqlite3 rolls '
                    'back what was not committed) and write metadata.yaml from it, marking '
                    'the recording as cut if it was. Exit 0, or 1 if the bag cannot be read.')
    reindex.add_argument('bag', metavar='BAG', help='bag directory')
    reindex.set_defaults(handler=command_reindex)


def _sampling_arguments(parser):
    """Add --period and --max-samples to a sub-command that samples a journey."""
    parser.add_argument('--period', type=float, default=defaults.SAMPLE_PERIOD,
                        help='sampling period in s (default %(default)s)')
    parser.add_argument('--max-samples', type=int, default=10_000_000,
                        help='refuse to write more samples than this (default %(default)s)')


def build_parser():
    """Return the argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog='lift-kinematics',
        description='Ideal lift kinematics (Peters): time-optimal, jerk-limited journeys.')
    commands = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    plan = commands.add_parser('plan', help='condition, switch times, duration and peaks')
    _journey_arguments(plan)
    plan.add_argument('--json', action='store_true', help='print JSON')
    plan.set_defaults(handler=command_plan)

    sample = commands.add_parser('sample', help='CSV of t,J,A,V,D on a uniform period')
    _journey_arguments(sample)
    _sampling_arguments(sample)
    sample.add_argument('-o', '--output', help='CSV file (default: standard output)')
    sample.set_defaults(handler=command_sample)

    plot = commands.add_parser('plot', help='PNG of J, A, V, D against time')
    _journey_arguments(plot)
    _sampling_arguments(plot)
    plot.add_argument('-o', '--output', required=True, help='PNG file to write')
    plot.add_argument('--dpi', type=int, default=120, help='resolution (default %(default)s)')
    plot.set_defaults(handler=command_plot)

    table = commands.add_parser('table', help='flight times of 1, 2, ... N floor runs')
    floors = table.add_mutually_exclusive_group(required=True)
    floors.add_argument('--interfloor-height', type=float, metavar='H',
                        help='height between floors in m (with --floors)')
    floors.add_argument('--levels', type=float, nargs='+', metavar='L',
                        help='floor levels in m, ascending')
    floors.add_argument('--config', metavar='YAML',
                        help="floor heights and door times from a node parameter file "
                        "(floor_heights, door_close_time, door_open_time)")
    table.add_argument('--floors', type=int, metavar='N', help='number of floors to tabulate')
    table.add_argument('--start-delay', type=float, default=0.0, metavar='S',
                       help='start-up delay in s added to each run (CIBSE: 0.2-0.5)')
    table.add_argument('--door-close', type=float, metavar='S',
                       help='door closing time in s (performance time; default: '
                       "--config's door_close_time, else 0)")
    table.add_argument('--door-open', type=float, metavar='S',
                       help='door opening time in s (performance time; default: '
                       "--config's door_open_time, else 0)")
    table.add_argument('--advance-opening', type=float, default=0.0, metavar='S',
                       help='s before the stop that the doors start to open')
    _add_limit_arguments(table)
    table.add_argument('--json', action='store_true', help='print JSON')
    table.set_defaults(handler=command_table)

    _add_bag_commands(commands)
    return parser


def main(argv=None, out=None):
    """Run the command line; return the exit status (0 ok, 2 bad arguments)."""
    out = out or sys.stdout
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.handler(args, out)
    except (ValueError, TypeError, CommandError, OSError) as error:
        parser.exit(2, f'{parser.prog} {args.command}: error: {error}\n')
    except KeyboardInterrupt:
        return 130
    return status or 0


if __name__ == '__main__':
    sys.exit(main())
