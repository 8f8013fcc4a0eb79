#!/usr/bin/env python3
"""Write the parameters' table in docs/node.md from the node's one table of them.

The source is :data:`lift_kinematics.car.parameters.PARAMETERS`; the page's rows between
its two marker lines (BEGIN, END) are written from it, one a parameter, and the rest of the
page is left as it is. After changing the table::

    .venv/bin/python tools/parameter_docs.py           # rewrite the page's table
    .venv/bin/python tools/parameter_docs.py --check   # exit 1 if the page's is not the table's

(``test/ros/test_parameters.py`` runs the check.)
"""

import argparse
import pathlib
import sys

from lift_kinematics.car.parameters import PARAMETERS

PAGE = pathlib.Path(__file__).resolve().parent.parent / 'docs' / 'node.md'
BEGIN = ('<!-- The table below is written by tools/parameter_docs.py from '
         'lift_kinematics/car/parameters.py: change it there. -->')
END = '<!-- End of the written table. -->'
HEADER = ('| parameter | type | default | range | applied by | what it is |\n'
          '|---|---|---|---|---|---|')
LONG_LIST = 6  # a longer default list is shown as its first four items, ..., its last
_POWERS = {'2': '²', '3': '³'}


def _unit(unit):
    """Return a unit as the page writes it (m/s^2: m/s²)."""
    base, power, exponent = unit.partition('^')
    return base + _POWERS[exponent] if power else unit


def _value(value):
    """Return a default as a YAML file would write it (lists shortened past LONG_LIST)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return f"`'{value}'`"
    if isinstance(value, list):
        items = [repr(item) for item in value]
        if len(items) > LONG_LIST:
            items = items[:4] + ['...', items[-1]]
        return f"`[{', '.join(items)}]`"
    return repr(value)


def row(name, spec):
    """Return the Markdown row of parameter ``name`` (a |, the cells' separator, escaped)."""
    default = _value(spec.default) + ('' if spec.in_config else ' (not in the YAML)')
    cells = (f'`{name}`' + (f' ({_unit(spec.unit)})' if spec.unit else ''), spec.type,
             default, spec.constraints(), ', '.join(spec.applies) or 'start-up (read-only)',
             spec.description)
    return '| ' + ' | '.join(cell.replace('|', '\\|') for cell in cells) + ' |'


def table():
    """Return the lines from BEGIN to END, both included, written from PARAMETERS."""
    rows = '\n'.join(row(name, spec) for name, spec in PARAMETERS.items())
    return f'{BEGIN}\n{HEADER}\n{rows}\n{END}'


def rewritten(page):
    """Return the text ``page`` with its lines from BEGIN to END written anew.

    :raises ValueError: if the page lacks either marker line
    """
    before, begin, rest = page.partition(BEGIN + '\n')
    _, end, after = rest.partition(END + '\n')
    if not begin or not end:
        raise ValueError(f'{PAGE} needs the lines {BEGIN!r} and {END!r} around the table')
    return f'{before}{table()}\n{after}'


def main(argv=None):
    """Rewrite the page's table, or with ``--check`` say whether it is the table's.

    :return: exit status: 0, or 1 if ``--check`` found the page's table out of date
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='change nothing; exit 1 if the page is not what would be written')
    args = parser.parse_args(argv)
    page = PAGE.read_text()
    new = rewritten(page)
    if args.check:
        if new != page:
            print(f'{PAGE}: the parameters table is not the one in '
                  'lift_kinematics/car/parameters.py: run tools/parameter_docs.py',
                  file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(new)
    return 0


if __name__ == '__main__':
    sys.exit(main())
