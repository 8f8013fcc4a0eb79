"""What ``lift_kinematics_node --help`` and ``lift_sim_node --help`` print: usage, parameters.

Written from the node's table (``{name: Spec}``), so it lists what the node declares: each
parameter with its type, unit, default and description.
"""

import textwrap

import yaml

WIDTH = 92  # characters a line
_ROS_ARGUMENTS = (
    ('--params-file FILE', 'parameters from a YAML file (blocks keyed /** or by node name)'),
    ('-p NAME:=VALUE', 'one parameter; of files and -p the last to name a parameter counts'),
    ('-r __node:=NAME', "the node's name (the default below); -r __ns:=/NS its namespace"),
    ('-r FROM:=TO', 'a remap of a topic or service name'),
    ('--log-level LEVEL', 'debug, info, warn, error or fatal'),
)


def usage(program, summary, default_name, table, described_in):
    """Return the usage text of ``program``.

    :param summary: one sentence of what it is
    :param default_name: the node's name without ``-r __node:=``
    :param table: its parameters, ``{name: Spec}``
    :param described_in: where the parameters are described (a docs page and anchor)
    """
    lines = [f'usage: {program} [-h] [--ros-args ROS_ARGUMENT ...]', '',
             *textwrap.wrap(summary, WIDTH), '', 'options:',
             '  -h, --help            this text', '', 'ROS arguments (after --ros-args):']
    lines += [f'  {flag:<22}{text}' for flag, text in _ROS_ARGUMENTS]
    lines += ['', f'node name: {default_name}', '', *textwrap.wrap(
        f'parameters (described in {described_in}; a value of the wrong type or an unknown '
        'name ends the node with one FATAL line):', WIDTH)]
    for name, spec in table.items():
        unit = f', {spec.unit}' if spec.unit else ''
        rules = f'; {spec.constraints()}' if spec.constraints() else ''
        lines += textwrap.wrap(
            f'{name} ({spec.type}{unit}, default {_yaml(spec.default)}{rules}): '
            f'{spec.description}', WIDTH, initial_indent='  ', subsequent_indent='      ')
    return '\n'.join(lines)


def _yaml(value):
    """Return ``value`` as a params file writes it (true, 2.5, G, '1', [B1, G, '1'])."""
    return yaml.safe_dump(value, default_flow_style=True, width=float('inf')).strip() \
        .removesuffix('...').strip()
