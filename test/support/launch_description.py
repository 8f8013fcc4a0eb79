"""A launch file's description and the command lines ``ros2 launch`` would run, without it.

The launch packages (``launch``, ``launch_ros``) are not installable here (no ROS 2 launch
on PyPI). :func:`describe` runs a launch file's ``generate_launch_description`` with
stand-ins for the few names our launch files import, which do what the real ones do with
what they are given: a ``DeclareLaunchArgument`` takes the given value or its default and
refuses one outside its ``choices``; a ``LaunchConfiguration`` performs to the argument's
value; an ``OpaqueFunction`` is called with the context and gives its actions; a
``launch_ros`` ``Node`` keeps its keywords. Any other name fails the import, naming it.
:func:`command_line` turns a Node into the arguments launch_ros starts it with: the
executable in the package's ``lib/<package>/``, ``-r __node:=``, one ``--params-file`` per
parameters entry (a dict written as a ``/**`` params file, as launch_ros does) and the
remaps.
"""

from dataclasses import dataclass, field
import importlib.util
import sys
import types
from typing import NamedTuple, Optional

import yaml


class LaunchRefused(Exception):
    """A launch argument ``ros2 launch`` would refuse (the text says why)."""


@dataclass
class DeclareLaunchArgument:
    """Stand-in of launch.actions.DeclareLaunchArgument."""

    name: str
    default_value: Optional[str] = None
    choices: Optional[list] = None
    description: str = ''


@dataclass
class OpaqueFunction:
    """Stand-in of launch.actions.OpaqueFunction."""

    function: object
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)


@dataclass
class LaunchConfiguration:
    """Stand-in of launch.substitutions.LaunchConfiguration."""

    variable_name: str

    def perform(self, context):
        """Return the launch argument's value (a string)."""
        return context.launch_configurations[self.variable_name]


@dataclass
class LaunchDescription:
    """Stand-in of launch.LaunchDescription."""

    entities: list


@dataclass
class Node:
    """Stand-in of launch_ros.actions.Node: the keywords it was given."""

    package: str
    executable: str
    name: Optional[str] = None
    namespace: Optional[str] = None
    parameters: list = field(default_factory=list)
    remappings: list = field(default_factory=list)
    arguments: list = field(default_factory=list)
    output: Optional[str] = None


_STAND_INS = {
    'launch': {'LaunchDescription': LaunchDescription},
    'launch.actions': {'DeclareLaunchArgument': DeclareLaunchArgument,
                       'OpaqueFunction': OpaqueFunction},
    'launch.substitutions': {'LaunchConfiguration': LaunchConfiguration},
    'launch_ros': {},
    'launch_ros.actions': {'Node': Node},
}


@dataclass
class Description:
    """A launch file evaluated for some arguments: their values and the nodes it starts."""

    arguments: dict  # name: DeclareLaunchArgument
    values: dict  # name: value (str)
    nodes: list  # Node stand-ins, in launch order


def _load(path):
    """Import the launch file at ``path`` with the stand-ins in place of the launch packages."""
    saved = {name: sys.modules.get(name) for name in _STAND_INS}
    try:
        for name, attributes in _STAND_INS.items():
            module = types.ModuleType(name)
            module.__dict__.update(attributes)
            sys.modules[name] = module
        spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = module


def describe(path, **given):
    """Return the :class:`Description` of the launch file ``path`` for arguments ``given``.

    :raises LaunchRefused: for an argument the file does not declare, one outside its
        choices, or one with neither a value nor a default
    """
    module = _load(path)
    entities = module.generate_launch_description().entities
    arguments = {e.name: e for e in entities if isinstance(e, DeclareLaunchArgument)}
    unknown = sorted(set(given) - set(arguments))
    if unknown:
        raise LaunchRefused(f'{path.name} declares no argument {unknown}')
    values = {}
    for name, argument in arguments.items():
        value = given.get(name, argument.default_value)
        if value is None:
            raise LaunchRefused(f'argument {name!r} needs a value')
        if argument.choices is not None and value not in argument.choices:
            raise LaunchRefused(f'argument {name!r}: {value!r} is not one of '
                                f'{argument.choices}')
        values[name] = value
    context = types.SimpleNamespace(launch_configurations=dict(values))
    nodes = []
    for entity in entities:
        if isinstance(entity, OpaqueFunction):
            nodes += entity.function(context, *entity.args, **entity.kwargs)
        elif isinstance(entity, Node):
            nodes.append(entity)
    return Description(arguments, values, nodes)


class Command(NamedTuple):
    """How launch_ros starts a Node.

    ``executable --ros-args -r __node:=name [-r __ns:=namespace]``, then ``arguments``: the
    params files and the remaps.
    """

    executable: str
    name: str
    namespace: str  # '' for the root namespace
    arguments: list


def command_line(node, params_dir):
    """Return the :class:`Command` launch_ros starts ``node`` with.

    Dict parameters are written into ``params_dir`` as params files (``/**`` keyed).
    """
    from ament_index_python.packages import get_package_prefix
    executable = f'{get_package_prefix(node.package)}/lib/{node.package}/{node.executable}'
    arguments = []
    for index, entry in enumerate(node.parameters):
        if isinstance(entry, dict):
            path = params_dir / f'{node.name}_{index}.yaml'
            path.write_text(yaml.safe_dump({'/**': {'ros__parameters': entry}}))
            entry = path
        arguments += ['--params-file', str(entry)]
    for source, target in node.remappings:
        arguments += ['-r', f'{source}:={target}']
    return Command(executable, node.name, node.namespace or '', arguments)
