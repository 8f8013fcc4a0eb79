"""The ``lift-kinematics`` command: plan, sample, plot and tabulate ideal lift journeys.

    lift-kinematics plan 8 -v 2.5 -a 1 -j 2 [--json]
    lift-kinematics sample 8 --period 0.01 [-o journey.csv]
    lift-kinematics plot 8 -o journey.png
    lift-kinematics table --interfloor-height 3.5 --floors 10 --start-delay 0.3 [--json]
    lift-kinematics table --config config/lift_kinematics.yaml --advance-opening 0.5

    lift-kinematics record BAG [--storage mcap|sqlite3] [--duration S] [--joint-states TOPIC]
        [--imu TOPIC]
    lift-kinematics check-bag BAG [--max-tracking-error M]
    lift-kinematics reindex BAG
    lift-kinematics ride-quality BAG [--imu TOPIC] [--json] [--plot FILE.png] [--limits YAML]

The bag commands load their modules (:mod:`lift_kinematics.bags.record`,
:mod:`lift_kinematics.bags.check`, :mod:`lift_kinematics.bags.reindex`,
:mod:`lift_kinematics.bags.ride_quality`) only when run, so the
others never import rclpy or rosbags. Bad arguments print an error line on stderr (after
argparse's usage line for a malformed command line) and exit with status 2; ``check-bag``
exits 1 for a bag that fails or cannot be read, 3 for a cut recording whose checks all
passed, and ``reindex`` 1 for a bag it cannot read; ``record`` 1 when nothing of its node
came (an OUTPUT that exists is a bad argument); ``ride-quality`` 1 for a bag it cannot
read, a topic asked for that it lacks, no run found, or a figure over its ``--limits``.
Nothing prints a traceback.
"""

import argparse
import importlib.metadata
import json
import math
import os
import signal
import sys

import numpy as np

from lift_kinematics.car.ratings import four_jerk_fields
from lift_kinematics.car.door_motion import DOOR_LOCK_TOLERANCE, make_door
from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.plan import defaults
from lift_kinematics.plan.door_times import check_door_time
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.ros.permissions import node_interfaces, policy_xml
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


# The limits' options: (name in LiftLimits and the node's parameters, flags, the paper's symbol
# and unit, the library default). An option not given takes --config's value, else the default.
LIMIT_OPTIONS = (
    ('max_velocity', ('-v', '--max-velocity'), 'v, maximum velocity in m/s',
     defaults.MAX_VELOCITY),
    ('max_acceleration', ('-a', '--max-acceleration'), 'a, maximum acceleration in m/s^2',
     defaults.MAX_ACCELERATION),
    ('max_jerk', ('-j', '--max-jerk'), 'j, maximum jerk in m/s^3', defaults.MAX_JERK),
)
# The four jerks and the deceleration limit (docs/four_jerks.md), named as the node's
# parameters: (name, flag, text, what 0 or not given means). Not given: --config's, else 0.
FOUR_JERK_OPTIONS = (
    ('jerk_start', '--jerk-start', 'j1, jerk raising the acceleration from rest in m/s^3',
     'max_jerk'),
    ('jerk_end_accel', '--jerk-end-accel', 'j2, jerk ending the acceleration in m/s^3',
     'max_jerk'),
    ('jerk_start_decel', '--jerk-start-decel', 'j3, jerk starting the deceleration in m/s^3',
     'max_jerk'),
    ('jerk_stop', '--jerk-stop', 'j4, jerk ending the deceleration at the stop in m/s^3',
     'max_jerk'),
    ('max_deceleration', '--max-deceleration', 'b, maximum deceleration in m/s^2',
     'max_acceleration'),
)
# The library's argument names in its errors, and the options that set them.
OPTION_OF_ARGUMENT = {
    'max_velocity': '--max-velocity', 'max_acceleration': '--max-acceleration',
    'max_jerk': '--max-jerk', **{name: flag for name, flag, *_ in FOUR_JERK_OPTIONS},
    'sample_period': '--period', 'max_samples': '--max-samples',
    'floor_levels': '--levels', 'interfloor_height': '--interfloor-height',
    'floors': '--floors', 'start_delay': '--start-delay', 'door_close': '--door-close',
    'door_open': '--door-open', 'advance_opening': '--advance-opening',
}


def _add_limit_arguments(parser, config_too=False):
    """Add -v/-a/-j (the paper's v, a, j); not given, they take the library defaults."""
    for name, flags, text, default in LIMIT_OPTIONS:
        where = "--config's, else " if config_too else ''
        parser.add_argument(*flags, dest=name, type=float, default=None,
                            metavar=name.split('_')[1][0].upper(),
                            help=f'{text} (default {where}{default})')
    for name, flag, text, instead in FOUR_JERK_OPTIONS:
        where = "--config's, else " if config_too else ''
        parser.add_argument(flag, dest=name, type=float, default=None, metavar=name[0].upper(),
                            help=f'{text}; 0: as --{instead.replace("_", "-")} (default '
                            f'{where}0)')


def _limits(args, parameters=None):
    """Build LiftLimits from the parsed limit options, else ``parameters``, else defaults.

    -v/-a/-j and the four jerks' options, else ``parameters`` (a node's), else the library's
    defaults; a four-jerk option 0 or not given is as -j (or -a, for b).
    """
    values = []
    for name, _, _, default in LIMIT_OPTIONS:
        given = getattr(args, name)
        values.append(given if given is not None else (parameters or {}).get(name, default))
    four = {}
    for name, *_ in FOUR_JERK_OPTIONS:
        given = getattr(args, name)
        value = given if given is not None else (parameters or {}).get(name, 0.0)
        if value != 0.0:
            four[name] = value
    return LiftLimits(*values, **four)


def _journey_arguments(parser):
    """Add the journey distance and the limits to a sub-command."""
    parser.add_argument('distance', type=float,
                        help='d, travel distance in m (negative: downward journey)')
    _add_limit_arguments(parser)


def _journey(args):
    """Plan the journey the arguments describe."""
    return plan_journey(args.distance, _limits(args))


def journey_summary(journey):
    """Return a JSON-ready dict of a journey's condition, times and peaks (SI units).

    The peak velocity is signed as the distance (up positive: -2.5 for ``plan -8``); the
    peak acceleration is a magnitude (a journey has both signs).
    """
    limits = journey.limits
    summary = {
        'distance': journey.distance,
        'max_velocity': limits.max_velocity,
        'max_acceleration': limits.max_acceleration,
        'max_jerk': limits.max_jerk,
        'condition': journey.condition,
        'switch_times': journey.switch_times.tolist(),
        'journey_time': journey.duration,
        'peak_velocity': math.copysign(journey.peak_velocity, journey.distance),
        'peak_acceleration': journey.peak_acceleration,
    }
    if not limits.one_jerk:  # each jerk and b as used; T1..T7, the case, the slow-down's peak
        summary.update(four_jerk_fields(limits), phase_times=list(journey.phase_times),
                       case=journey.case, peak_deceleration=journey.peak_deceleration)
    return summary


def command_plan(args, out):
    """Print the condition, switch times, duration and peaks of one journey."""
    journey = _journey(args)
    summary = journey_summary(journey)
    if args.json:
        json.dump(summary, out, indent=2)
        out.write('\n')
        return
    switch = '  '.join(f't{i}={t:.6g}' for i, t in enumerate(summary['switch_times'], 1))
    four = ''
    if 'case' in summary:
        jerks = '  '.join(f'j{i}={summary[name]:.6g}' for i, (name, *_) in
                          enumerate(FOUR_JERK_OPTIONS[:4], 1))
        phases = '  '.join(f'T{i}={t:.6g}' for i, t in enumerate(summary['phase_times'], 1))
        four = (f"four jerks:        {jerks} m/s^3  b={summary['max_deceleration']:.6g} "
                f"m/s^2\n"
                f"case:              {summary['case']}\n"
                f"phases (s):        {phases}\n")
    out.write(f"distance:          {journey.distance:.6g} m\n"
              f"limits:            v={summary['max_velocity']:.6g} m/s  "
              f"a={summary['max_acceleration']:.6g} m/s^2  j={summary['max_jerk']:.6g} m/s^3\n"
              f"{four}"
              f"condition:         {journey.condition} ({CONDITION_NAMES[journey.condition]})\n"
              f"switch times (s):  {switch}\n"
              f"journey time:      {journey.duration:.6g} s\n"
              f"peak velocity:     {summary['peak_velocity']:.6g} m/s\n"
              f"peak acceleration: {journey.peak_acceleration:.6g} m/s^2\n"
              + (f"peak deceleration: {summary['peak_deceleration']:.6g} m/s^2\n"
                 if four else ''))


def _uniform_sample(args):
    """Plan the journey and sample it on the requested period, within the sample cap."""
    journey = _journey(args)
    return journey, journey.sample_uniform(args.period, max_samples=args.max_samples)


def command_sample(args, out):
    """Write t,J,A,V,D as CSV at full float64 precision."""
    _, sample = _uniform_sample(args)
    # Each value as the shortest decimal that reads back as the same float64 (0.03, not
    # 0.029999999999999999): exact, and what a person expects to read.
    table = np.column_stack(sample).astype(str)
    if args.output is None:
        np.savetxt(out, table, fmt='%s', delimiter=',', header='t,J,A,V,D', comments='')
        return
    np.savetxt(args.output, table, fmt='%s', delimiter=',', header='t,J,A,V,D', comments='')
    out.write(f'wrote {table.shape[0]} samples to {args.output}\n')


# The plot's size, inches (8 x 9: at --dpi 120 a 960 x 1080 image).
PLOT_SIZE = (8, 9)
LIMIT_STYLE = {'color': 'tab:red', 'linestyle': '--', 'linewidth': 0.9}


def draw_journey(journey, sample):
    """Return a matplotlib Figure of J, A, V and D against time (the paper's Fig. 3).

    Each panel has its limit as dashed lines (±j, ±a, ±v; the distance d on D) and its peak
    value in its legend, the phase boundaries t1..tn and time ticks of its own. With four
    jerks (a :class:`~lift_kinematics.plan.journey.FourJerkJourney`) the J panel's dashed
    lines are each phase's own jerk, signed (+j1, −j2, −j3, +j4 upward, their mirror
    downward), the A panel's +a and −b likewise, and each of the seven phases of non-zero
    length is named at its middle on the J panel (j1, a, j2, v, j3, b, j4).

    :param journey: a :class:`~lift_kinematics.plan.journey.Journey` or FourJerkJourney
    :param sample: its samples (``journey.sample_uniform``)
    """
    from matplotlib.figure import Figure  # no pyplot: no global state, no GUI backend

    limits = journey.limits
    rows = [('J(t)', 'm/s³', sample.jerk, limits.max_jerk, 'j'),
            ('A(t)', 'm/s²', sample.acceleration, limits.max_acceleration, 'a'),
            ('V(t)', 'm/s', sample.velocity, limits.max_velocity, 'v'),
            ('D(t)', 'm', sample.position, None, 'd')]
    four = not limits.one_jerk
    if four:  # signed levels (the journey's direction) with their names
        sign = -1.0 if journey.distance < 0.0 else 1.0
        j1, j2, j3, j4 = limits.jerks
        rows[0] = rows[0][:3] + ([(sign * j1, 'j1'), (-sign * j2, 'j2'),
                                  (-sign * j3, 'j3'), (sign * j4, 'j4')], 'j')
        rows[1] = rows[1][:3] + ([(sign * limits.max_acceleration, 'a'),
                                  (-sign * limits.deceleration, 'b')], 'a')
    figure = Figure(figsize=PLOT_SIZE, layout='constrained')
    axes = figure.subplots(len(rows), 1, sharex=True)
    for axis, (label, unit, values, limit, symbol) in zip(axes, rows):
        name = label[0]
        if limit is None:
            axis.plot(sample.time, values, label=f'{name}, ends at {values[-1]:.4g} {unit}')
            axis.axhline(journey.distance, label=f'd = {journey.distance:.4g} {unit}',
                         **LIMIT_STYLE)
        else:
            axis.plot(sample.time, values, drawstyle='steps-post' if name == 'J' else 'default',
                      label=f'{name}, peak |{name}| = {np.max(np.abs(values)):.4g} {unit}')
            levels = limit if isinstance(limit, list) else None
            if levels is None:
                axis.axhline(limit, label=f'±{symbol} = {limit:g} {unit}', **LIMIT_STYLE)
                axis.axhline(-limit, **LIMIT_STYLE)
            for level, level_name in levels or ():
                axis.axhline(level, label=f'{level_name}: {level:+g} {unit}',
                             **LIMIT_STYLE)
        axis.legend(loc='best', fontsize=8, framealpha=0.9)
        axis.set_ylabel(f'{label} [{unit}]')
        axis.grid(True, alpha=0.3)
        axis.tick_params(labelbottom=True)
        for number, switch_time in enumerate(journey.switch_times, 1):
            axis.axvline(switch_time, color='grey', linestyle=':', linewidth=0.8)
            if axis is axes[0]:
                axis.annotate(f't{number}', (switch_time, 1.0), xycoords=('data', 'axes fraction'),
                              ha='center', va='bottom', fontsize=8)
    axes[-1].set_xlabel('t [s]')
    if four:
        _name_phases(axes[0], journey)
    jerks = (f'j1..j4={"/".join(f"{j:g}" for j in limits.jerks)} m/s³, '
             f'b={limits.deceleration:g} m/s²' if four else f'j={limits.max_jerk:g} m/s³')
    figure.suptitle(f'd={journey.distance:g} m, v={limits.max_velocity:g} m/s, '
                    f'a={limits.max_acceleration:g} m/s², {jerks}:{chr(10) if four else " "}'
                    f'condition {journey.condition}, journey {journey.duration:.4g} s')
    return figure


# The four-jerk template's seven phases, named as the plot marks them.
PHASE_NAMES = ('j1', 'a', 'j2', 'v', 'j3', 'b', 'j4')


def _name_phases(axis, journey):
    """Name each phase of non-zero length of a four-jerk journey at its middle, on ``axis``."""
    start = 0.0
    for length, name in zip(journey.phase_times, PHASE_NAMES):
        if length > 0.0:
            axis.annotate(name, (start + 0.5 * length, 0.5), xycoords=('data', 'axes fraction'),
                          ha='center', va='center', fontsize=8, color='tab:green')
        start += length


def command_plot(args, out):
    """Draw J, A, V and D against time with the limits and phase boundaries marked."""
    if not 1 <= args.dpi <= MAX_DPI:
        raise CommandError(f'--dpi must be 1 to {MAX_DPI}, got {args.dpi}')
    journey, sample = _uniform_sample(args)
    if journey.duration == 0.0:
        raise CommandError(f'a journey of {journey.distance:g} m does not move the car: '
                           'nothing to plot')
    draw_journey(journey, sample).savefig(args.output, dpi=args.dpi)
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
    (:data:`lift_kinematics.plan.defaults.DOOR_CLOSE_TIME`, ``DOOR_OPEN_TIME``). With a
    ``door_width`` > 0 (a power door) both are the door motion's exact duration (s), as the
    node takes them (:func:`lift_kinematics.car.door_motion.make_door`).

    :raises CommandError: for a value that is not a door time (see
        :func:`lift_kinematics.plan.door_times.check_door_time`), a bad door parameter, or
        door times that contradict the width
    """
    times = []
    for name, default in (('door_close_time', defaults.DOOR_CLOSE_TIME),
                          ('door_open_time', defaults.DOOR_OPEN_TIME)):
        try:
            times.append(check_door_time(name, parameters.get(name, default)))
        except (TypeError, ValueError) as error:
            raise CommandError(f'--config {path}: {error}') from None
    door = {name: parameters.get(name, PARAMETERS[name].default) for name in (
        'door_width', 'door_type', 'door_max_velocity', 'door_max_acceleration',
        'door_max_jerk')}
    if door['door_width'] == 0.0:
        return tuple(times)
    try:
        motion = make_door(times[1], times[0], door['door_width'], door['door_type'],
                           LiftLimits(door['door_max_velocity'], door['door_max_acceleration'],
                                      door['door_max_jerk']),
                           (defaults.DOOR_OPEN_TIME, defaults.DOOR_CLOSE_TIME))
    except (TypeError, ValueError) as error:
        raise CommandError(f'--config {path}: {error}') from None
    return motion.close_time, motion.open_time


def _config_limits(args, parameters):
    """Return the table's limits: the options, else the node's ratings in ``parameters``.

    :raises CommandError: for a rating in the file that is not a number
    """
    for name, *_ in LIMIT_OPTIONS + FOUR_JERK_OPTIONS:
        value = (parameters or {}).get(name)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise CommandError(f'--config {args.config}: {name} must be a number, got '
                               f'{value!r}')
    return _limits(args, parameters)


def command_table(args, out):
    """Print the flight-time and performance-time table for 1..N floor runs.

    The door times of the performance time: --door-close / --door-open where given, else with
    --config the node's door_close_time / door_open_time, else 0 (the flight time alone); the
    limits likewise: -v/-a/-j and --jerk-start .. --max-deceleration, else the node's
    parameters of those names, else the library's. The text table's first line says which it used.
    """
    levels, door_close, door_open, parameters = args.levels, 0.0, 0.0, None
    if args.interfloor_height is not None and args.floors is None:
        raise CommandError('--interfloor-height needs --floors N, the number of floors to '
                           'tabulate')
    if args.config is not None:
        parameters = config_parameters(args.config)
        levels = config_floor_heights(parameters, args.config)
        door_close, door_open = config_door_times(parameters, args.config)
    door_close = door_close if args.door_close is None else args.door_close
    door_open = door_open if args.door_open is None else args.door_open
    limits = _config_limits(args, parameters)
    rows = flight_time_table(limits, floor_levels=levels,
                             interfloor_height=args.interfloor_height, floors=args.floors,
                             start_delay=args.start_delay, door_close=door_close,
                             door_open=door_open, advance_opening=args.advance_opening)
    if args.json:
        json.dump([row._asdict() for row in rows], out, indent=2)
        out.write('\n')
        return
    source = f' (from --config {args.config} where not given)' if parameters else ''
    jerks = '' if limits.one_jerk else (
        f' j1..j4={"/".join(f"{j:g}" for j in limits.jerks)} m/s^3 '
        f'b={limits.deceleration:g} m/s^2')
    out.write(f'# v={limits.max_velocity:g} m/s a={limits.max_acceleration:g} m/s^2 '
              f'j={limits.max_jerk:g} m/s^3{jerks}{source}; door close {door_close:g} s, '
              f'door open {door_open:g} s, advance opening {args.advance_opening:g} s, '
              f'start delay {args.start_delay:g} s\n')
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


def _whole_positive(text):
    """Parse a whole number >= 1 for argparse."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be a whole number >= 1, got {text!r}')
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


def command_permissions(args, out):
    """Write the SROS2 policy that allows the lift node its interfaces (docs/security.md)."""
    namespace = args.node.rpartition('/')[0] or '/'
    text = policy_xml(node_interfaces(args.node, rmf=args.rmf, measured=args.measured,
                                      sim_time=args.sim_time), args.enclave or namespace)
    if args.output:
        with open(args.output, 'w') as policy:
            policy.write(text)
    else:
        out.write(text)


def command_record(args, out):
    """Record a node's topics into a bag until --duration or SIGINT/SIGTERM.

    The recorder reports on stdout itself (``out`` is the CLI's, unused here).
    """
    if args.joint_states in (f'{args.node}/{kind}' for kind in TOPIC_TYPES):
        raise CommandError(f'--joint-states {args.joint_states} is a topic of the node '
                           f'{args.node}, recorded anyway: give the measured car\'s (e.g. '
                           f'{MEASURED_TOPIC})')
    if os.path.lexists(args.output):
        raise CommandError(f'OUTPUT {args.output} exists already: record writes a new bag '
                           'directory')
    from lift_kinematics.bags import record  # imports rclpy and rosbags: only when recording
    return record.record(args.output, storage=args.storage, duration=args.duration,
                         node=args.node, joint_states=args.joint_states, imu=args.imu)


def command_check_bag(args, out):
    """Check a bag; write the report, return 0 only if it passes."""
    from lift_kinematics.bags.check import check_bag  # imports rosbags: only when checking
    report = check_bag(args.bag, args)
    out.write(report.text() + '\n')
    if report.problems:
        return 1
    return 3 if report.cut else 0


def _limits_file(path):
    """Return (source, {figure: limit}) of a ride-quality limits file (CommandError if bad)."""
    import yaml  # only this option reads YAML

    from lift_kinematics.ride.report import parse_limits
    try:
        with open(path, encoding='utf-8') as stream:
            return parse_limits(yaml.safe_load(stream), f'--limits {path}')
    except ValueError as error:
        raise CommandError(str(error)) from None
    except (OSError, yaml.YAMLError) as error:
        raise CommandError(f'cannot read --limits {path}: {error}') from None


def command_ride_quality(args, out):
    """Print the ride-quality report of every run in a bag; 1 if it fails (see the module)."""
    limits = _limits_file(args.limits) if args.limits else None
    from lift_kinematics.bags.ride_quality import ride_quality  # imports rosbags: when run
    from lift_kinematics.bags.typestore import BagError
    from lift_kinematics.ride import report as ride_report
    try:
        report, plots = ride_quality(args.bag, node=args.node, joint_states=args.joint_states,
                                     joint_name=args.joint_name, imu=args.imu)
    except BagError as error:
        print(f'ride-quality: {error}', file=sys.stderr)
        return 1
    lines, exceeded = ride_report.check_limits(report, limits[1]) if limits else ([], 0)
    if args.json:
        json.dump({key: report[key] for key in ('runs', 'notes', 'problems')}
                  | ({'limits': {'source': limits[0], 'checks': lines,
                                 'exceeded': exceeded}} if limits else {}), out, indent=2)
        out.write('\n')
    else:
        out.write(ride_report.text(report) + '\n')
        if limits:
            out.write(f'limits from {args.limits}' + (f' ({limits[0]})' if limits[0] else '')
                      + ':\n' + ''.join(f'  {line}\n' for line in lines)
                      + f'  {exceeded} figure(s) over their limit\n')
    if args.plot:
        from lift_kinematics.ride.plot import draw
        draw(plots).savefig(args.plot, dpi=100)
        if not args.json:
            out.write(f'wrote {args.plot}\n')
    return 1 if exceeded or report['problems'] or not report['runs'] else 0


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
    """Add ``record``, ``check-bag``, ``reindex``, ``ride-quality`` (modules load when run)."""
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
    record.add_argument('--imu', type=_topic_name, metavar='TOPIC',
                        help='also record a sensor_msgs/Imu on TOPIC (e.g. /lift_sim/imu, the '
                             'simulated car floor\'s accelerometer), for ride-quality')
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
    check.add_argument('--door-lock-tolerance', type=_positive, default=DOOR_LOCK_TOLERANCE,
                       metavar='M', help='a power door: the car may move only with its '
                       'panels within this of closed (m, default %(default)s)')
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

    ride = subparsers.add_parser(
        'ride-quality', help='ride-quality figures of each run in a bag (after ISO 18738-1)',
        description='Find each run in a rosbag2 bag and report, per run and side by side '
                    'for the node\'s reference (NODE/reference), the measured car '
                    '(--joint-states) and an accelerometer (--imu), with the closed form of '
                    'the announced motion: maximum and A95 acceleration and deceleration, '
                    'maximum jerk (0.5 s least-squares slope; and per jerk phase), maximum '
                    'speed and V95, distance, flight time, levelling, and Wk/Wd-weighted '
                    'vibration peak-to-peak (maximum and A95), after ISO 18738-1 as public '
                    'secondary sources describe it (docs/ride_quality.md; not a compliance '
                    'test). Exit 0; 1 for a bag that cannot be read, a topic asked for that '
                    'it lacks, no run, or a figure over its --limits.')
    ride.add_argument('bag', metavar='BAG', help='bag directory (or its .mcap/.db3 file)')
    ride.add_argument('--imu', type=_topic_name, metavar='TOPIC',
                      help='an accelerometer\'s sensor_msgs/Imu topic (e.g. /lift_sim/imu; a '
                           'real car\'s recording: a bag of that topic alone works)')
    ride.add_argument('--node', type=_node_name, default=None,
                      help='the lift node whose reference and announcements to read '
                           '(default: the only one in the bag)')
    ride.add_argument('--joint-states', type=_topic_name, default=MEASURED_TOPIC,
                      metavar='TOPIC', help='the measured car\'s sensor_msgs/JointState '
                      '(default %(default)s)')
    ride.add_argument('--joint-name', default=DEFAULT_JOINT_NAME, metavar='NAME',
                      help='the car\'s joint in the joint states (default %(default)s)')
    ride.add_argument('--json', action='store_true',
                      help='print JSON: {"runs": [...]}, figures in SI units (m/s^2)')
    ride.add_argument('--plot', metavar='FILE.png',
                      help='draw each run: z acceleration raw and filtered, speed, B0..B3')
    ride.add_argument('--limits', metavar='YAML',
                      help='check each run\'s figures against user-set limits (e.g. '
                           'config/ride_limits/*.yaml); exit 1 if one exceeds its limit')
    ride.set_defaults(handler=command_ride_quality)


def _sampling_arguments(parser):
    """Add --period and --max-samples to a sub-command that samples a journey."""
    parser.add_argument('--period', type=float, default=defaults.SAMPLE_PERIOD,
                        help='sampling period in s (default %(default)s)')
    parser.add_argument('--max-samples', type=_whole_positive, default=10_000_000,
                        help='refuse to write more samples than this (default %(default)s)')


def build_parser():
    """Return the argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog='lift-kinematics',
        description='Ideal lift kinematics (Peters): time-optimal, jerk-limited journeys.')
    parser.add_argument('--version', action='version',
                        version=f'%(prog)s {importlib.metadata.version("lift_kinematics")}')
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
                        help="floor heights, door times and ratings from a node parameter "
                        "file (floor_heights, door_close_time, door_open_time, max_velocity, "
                        "max_acceleration, max_jerk, jerk_start, jerk_end_accel, "
                        "jerk_start_decel, jerk_stop, max_deceleration); options given win")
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
    _add_limit_arguments(table, config_too=True)
    table.add_argument('--json', action='store_true', help='print JSON')
    table.set_defaults(handler=command_table)

    permissions = commands.add_parser(
        'permissions', help="SROS2 policy XML allowing exactly the lift node's interfaces")
    permissions.add_argument('--node', type=_node_name, default=DEFAULT_NODE,
                             help='the node\'s full name (default %(default)s)')
    permissions.add_argument('--enclave', help="the enclave's path (default: the node's "
                             'namespace)')
    permissions.add_argument('--rmf', action='store_true',
                             help='an Open-RMF lift (rmf_lift_name set): /lift_requests, '
                             '/lift_states')
    permissions.add_argument('--measured', default='', metavar='TOPIC',
                             help='its measured_joint_states topic (absolute)')
    permissions.add_argument('--sim-time', action='store_true', help='use_sim_time: /clock')
    permissions.add_argument('-o', '--output', help='policy file (default: standard output)')
    permissions.set_defaults(handler=command_permissions)

    _add_bag_commands(commands)
    return parser


def main(argv=None, out=None):
    """Run the command line; return the exit status (0 ok, 2 bad arguments)."""
    out = out or sys.stdout
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.handler(args, out)
    except BrokenPipeError:
        # The reader went away (`lift-kinematics sample 8 | head`): end quietly with the
        # shell's status for it, and let nothing write to the closed pipe at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except (ValueError, TypeError) as error:
        parser.exit(2, f'{parser.prog} {args.command}: error: {_in_options(error)}\n')
    except (CommandError, OSError) as error:
        parser.exit(2, f'{parser.prog} {args.command}: error: {error}\n')
    except KeyboardInterrupt:
        return 130
    return status or 0


def _in_options(error):
    """Return a library error's text with its argument named as the user's option.

    ``floors must be ...`` becomes ``--floors must be ...``: the library names its arguments
    first (:data:`OPTION_OF_ARGUMENT`); other text is kept.
    """
    text = str(error)
    name, _, rest = text.partition(' ')
    return f'{OPTION_OF_ARGUMENT[name]} {rest}' if name in OPTION_OF_ARGUMENT else text


if __name__ == '__main__':
    sys.exit(main())
