"""The ride-quality report as people read it: a table per run, and user-set limits.

Motion figures in SI units (m/s^2, m/s^3, m/s, m, s; the levelling in mm), vibration
(weighted peak-to-peak) in mg, 1 mg = 9.80665e-3 m/s^2. A figure not computed shows as '-'
and the reasons follow the table.

A limits file (YAML) names figures of the run's report by their JSON path and gives each
its largest value, a number in the figure's SI unit or a string with ``mg``::

    source: where the limits come from (printed with the check)
    limits:
      max_jerk: 2.0                          # m/s^3
      vibration.z.max_peak_to_peak: 15 mg
"""

import math

MG = 9.80665e-3  # m/s^2
ROWS = (  # (label, JSON path, unit, scale)
    ('max acceleration', 'max_acceleration', 'm/s^2', 1.0),
    ('A95 acceleration', 'a95_acceleration', 'm/s^2', 1.0),
    ('max deceleration', 'max_deceleration', 'm/s^2', 1.0),
    ('A95 deceleration', 'a95_deceleration', 'm/s^2', 1.0),
    ('max jerk', 'max_jerk', 'm/s^3', 1.0),
    ('  j1 (speed-up starts)', 'jerks.0', 'm/s^3', 1.0),
    ('  j2 (speed-up ends)', 'jerks.1', 'm/s^3', 1.0),
    ('  j3 (slow-down starts)', 'jerks.2', 'm/s^3', 1.0),
    ('  j4 (slow-down ends)', 'jerks.3', 'm/s^3', 1.0),
    ('max velocity', 'max_velocity', 'm/s', 1.0),
    ('V95', 'v95', 'm/s', 1.0),
    ('distance', 'distance', 'm', 1.0),
    ('flight time', 'flight_time', 's', 1.0),
    ('levelling', 'levelling', 'mm', 1e3),
    ('vibration x max pk-pk (Wd)', 'vibration.x.max_peak_to_peak', 'mg', 1 / MG),
    ('vibration x A95 pk-pk (Wd)', 'vibration.x.a95_peak_to_peak', 'mg', 1 / MG),
    ('vibration y max pk-pk (Wd)', 'vibration.y.max_peak_to_peak', 'mg', 1 / MG),
    ('vibration y A95 pk-pk (Wd)', 'vibration.y.a95_peak_to_peak', 'mg', 1 / MG),
    ('vibration z max pk-pk (Wk, const. a)', 'vibration.z.max_peak_to_peak', 'mg', 1 / MG),
    ('vibration z A95 pk-pk (Wk, const. a)', 'vibration.z.a95_peak_to_peak', 'mg', 1 / MG),
    ('vibration z max pk-pk (Wk, changing a)', 'vibration.z_non_constant.max_peak_to_peak',
     'mg', 1 / MG),
    ('vibration z A95 pk-pk (Wk, changing a)', 'vibration.z_non_constant.a95_peak_to_peak',
     'mg', 1 / MG),
)
COLUMNS = ('closed form', 'reference', 'measured', 'imu')


def lookup(figures, path):
    """Return the value at ``path`` ('vibration.z.max_peak_to_peak', 'jerks.0') or None."""
    value = figures
    for part in path.split('.'):
        if isinstance(value, list):
            value = value[int(part)] if int(part) < len(value) else None
        elif isinstance(value, dict):
            value = value.get(part)
        else:
            return None
        if value is None:
            return None
    return value


def _cell(value, scale):
    """Return a figure as the table shows it."""
    return '-' if value is None else f'{value * scale:.4g}'


def run_table(run):
    """Return the lines of one run's table: each source a column, the closed form first."""
    columns = [c for c in COLUMNS if (c == 'closed form' and run['closed_form'])
               or c in run['sources']]
    figures = {c: run['closed_form'] if c == 'closed form' else run['sources'][c]
               for c in columns}
    start = '-' if run['start'] is None else f'{run["start"]:.3f} s'
    stop = '-' if run['stop'] is None else f'{run["stop"]:.3f} s'
    lines = [f'run {run["run"]}: {run["direction"]}, start {start}, stop {stop} '
             f'(found in {run["source"]})'
             + (f'; {run["closed_form"]["motion"]}' if run['closed_form'] else '')]
    lines.append(f'  {"figure":<40} {"unit":<6}' + ''.join(f'{c:>13}' for c in columns))
    for label, path, unit, scale in ROWS:
        lines.append(f'  {label:<40} {unit:<6}' + ''.join(
            f'{_cell(lookup(figures[c], path), scale):>13}' for c in columns))
    for c in columns[1 if run['closed_form'] else 0:]:
        for why in figures[c].get('missing', []):
            lines.append(f'  {c}: not computed: {why}')
    return lines


def text(report):
    """Return the whole report as printable text."""
    lines = list(report['notes'])
    lines.append('figures after ISO 18738-1 as public sources describe it (not a compliance '
                 'test); vibration weighted after ISO 2631-1, 1 mg = 9.80665e-3 m/s^2')
    for run in report['runs']:
        lines.append('')
        lines.extend(run_table(run))
    if not report['runs']:
        lines.append('no run found')
    for problem in report['problems']:
        lines.append(f'PROBLEM: {problem}')
    return '\n'.join(lines)


def parse_limits(document, where):
    """Return (source text, {path: largest value in SI}) of a limits file's YAML document.

    :raises ValueError: naming what is wrong (an unknown figure, a value that is no number:
        a YAML boolean, ``true`` or ``yes``, is none either)
    """
    known = {path for _, path, _, _ in ROWS}
    if not isinstance(document, dict) or not isinstance(document.get('limits'), dict):
        raise ValueError(f'{where}: expected a mapping with "limits: {{figure: value}}"')
    limits = {}
    for path, value in document['limits'].items():
        if path not in known:
            raise ValueError(f'{where}: unknown figure {path!r} (known: '
                             f'{", ".join(sorted(known))})')
        if isinstance(value, bool):  # YAML's true/yes/on: float() would take it as 1
            raise ValueError(f'{where}: {path}: {value!r} (a YAML boolean) is not a number')
        scale = 1.0
        if isinstance(value, str) and value.strip().endswith('mg'):
            value, scale = value.strip()[:-2], MG
        try:
            number = float(value) * scale
        except (TypeError, ValueError):
            raise ValueError(f'{where}: {path}: {value!r} is not a number (or "N mg")') from None
        if not math.isfinite(number):
            raise ValueError(f'{where}: {path}: {value!r} is not a finite number')
        limits[path] = number
    return str(document.get('source', '')), limits


def check_limits(report, limits):
    """Return (lines, exceeded count) of each run's figures against ``limits``."""
    lines, exceeded = [], 0
    for run in report['runs']:
        for path, limit in limits.items():
            value = lookup(run, path)
            if value is None:
                lines.append(f'run {run["run"]}: {path} not computed: not checked')
            elif value > limit:
                exceeded += 1
                lines.append(f'run {run["run"]}: {path} = {value:.6g} exceeds its limit '
                             f'{limit:.6g}')
    return lines, exceeded
