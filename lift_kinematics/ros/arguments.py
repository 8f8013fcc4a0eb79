"""The parameter overrides of the ROS arguments, read as rcl reads each one, the last winning.

rcl reads every ``--params-file`` and ``-p`` of the ROS arguments into one table of values by
node-name pattern (``/**``, ``/lift_kinematics``, ...) and parameter, with one slot per type in
each: a value replaces an earlier one of its own type only. rclpy (``Node.__init__``, through
``rcl_arguments_get_param_overrides``) then takes the first slot set of bool, integer,
double, string, the lists, and lets the pattern rcl met last (by first appearance) win. So
``tools/run_node.sh -p max_velocity:=fast`` (``--params-file config/lift_kinematics.yaml -p
max_velocity:=fast``) gave the node the file's 2.5 m/s and no word; ``-p floor_names:=[]``
after that file kept the file's list; and a ``-p`` lost to a ``/lift_kinematics:`` block of a
file before it.

This module reads the same arguments again, each source on its own, and types every value by
rcl's rules (:func:`typed`), so that :meth:`CommandLine.overrides` gives each parameter of a
node the value of the last source that names it: files and ``-p`` in command-line order, a
file's blocks in the file's order. ``test/ros/test_arguments.py`` checks the typing against
rcl's own. :func:`init` initialises rclpy with the arguments and keeps what it read for the
context; :mod:`lift_kinematics.ros.parameters` takes it from there.
"""

from dataclasses import dataclass
from fractions import Fraction
import re
import sys
import weakref

from rclpy.parameter import Parameter
import yaml

# The ROS argument flags followed by a value (rcl's arguments.c), and those of them read here.
_PARAMETER_FLAGS = ('-p', '--param')
_FILE_FLAG = '--params-file'
_VALUED_FLAGS = {*_PARAMETER_FLAGS, _FILE_FLAG, '-r', '--remap', '--log-level',
                 '--log-config-file', '-e', '--enclave'}
# rcl_yaml_param_parser's get_value: the unquoted words of a bool.
_TRUE = {'Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON'}
_FALSE = {'N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF'}
# Its YAML spellings of infinity and NaN, read before C's strtod.
_YAML_SPECIALS = {
    **{f'{sign}.{word}': float(f'{sign}inf') for sign in ('', '+', '-')
       for word in ('inf', 'Inf', 'INF')},
    **{f'.{word}': float('nan') for word in ('nan', 'NaN', 'NAN')}}
# What C's strtol (base 0) and strtod read whole, after white space (the C locale).
_C_SPACE = r'[ \t\n\v\f\r]*'
_C_INTEGER = re.compile(_C_SPACE + r'([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_C_DOUBLE = re.compile(_C_SPACE + r'([+-]?)(?:'
                       r'(?P<hex>0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)'
                       r'(?:[pP][+-]?[0-9]+)?)'
                       r'|(?P<dec>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)'
                       r'|(?P<inf>[iI][nN][fF](?:[iI][nN][iI][tT][yY])?)'
                       r'|(?P<nan>[nN][aA][nN](?:\([0-9A-Za-z_]*\))?))')
_INT64 = range(-2 ** 63, 2 ** 63)
_SMALLEST_NORMAL = sys.float_info.min
_ARRAYS = {Parameter.Type.BOOL: Parameter.Type.BOOL_ARRAY,
           Parameter.Type.INTEGER: Parameter.Type.INTEGER_ARRAY,
           Parameter.Type.DOUBLE: Parameter.Type.DOUBLE_ARRAY,
           Parameter.Type.STRING: Parameter.Type.STRING_ARRAY}
# The command lines read by init, by the context they initialised.
_READ = weakref.WeakKeyDictionary()


class ArgumentsRefused(ValueError):
    """A ``-p`` or ``--params-file`` rcl cannot read, or a rule without its flag; says why.

    :attr:`name` is the parameter whose value cannot be read ('' if none: a file that cannot
    be read at all, a rule without its flag).
    """

    def __init__(self, text, name=''):
        """Say ``text``; ``name`` is the parameter whose value cannot be read, if one."""
        super().__init__(text)
        self.name = name


@dataclass(frozen=True)
class Override:
    """One parameter's value from one source of the command line.

    ``parameter`` is typed as rcl types it (NOT_SET for an empty list or no value: rcl sets
    nothing then); ``source`` is the argument as given (``-p max_velocity:=fast``) or the
    file's path.
    """

    parameter: Parameter
    source: str


class CommandLine:
    """Every ``-p`` and ``--params-file`` entry of a command line, in order."""

    def __init__(self, entries):
        """Keep ``entries``: (node-name pattern, :class:`Override`) in command-line order."""
        self._entries = entries

    def overrides(self, fqn):
        """Return ``{name: Override}`` for the node of full name ``fqn``: the last of each name.

        A pattern matches as rclpy matches it: a leading '/' added, ``/*`` one name,
        ``/**`` any number of them.
        """
        found = {}
        for pattern, override in self._entries:
            if _matches(pattern, fqn):
                found.pop(override.parameter.name, None)  # the last one says it, in order
                found[override.parameter.name] = override
        return found


def _matches(pattern, fqn):
    """Return whether node-name ``pattern`` (of a file's block or a ``-p`` prefix) is ``fqn``."""
    regex = ('' if pattern.startswith('/') else '/') + pattern
    return re.fullmatch(regex.replace('/*', r'(/\w+)'), fqn) is not None


def plain_arguments(argv):
    """Return the arguments of ``argv`` outside its ``--ros-args`` sections, but the first.

    The first is the program's name (unless it opens the ROS arguments itself).
    """
    found = []
    inside = False
    for index, argument in enumerate(argv):
        if argument == '--ros-args':
            inside = True
        elif inside and argument == '--':
            inside = False
        elif not inside and index:
            found.append(argument)
    return found


def read(argv):
    """Return the :class:`CommandLine` of the ROS arguments in ``argv`` (its ``--ros-args``).

    :raises ArgumentsRefused: for a value or a file rcl cannot read either, or a rule
        without its flag (``-p``, ``-r``), which rcl would call an unknown ROS argument
    """
    entries = []
    for flag, value in _ros_arguments(argv):
        if flag in _PARAMETER_FLAGS:
            entries.append(_rule(f'{flag} {value}', value))
        elif flag == _FILE_FLAG:
            entries.extend(_file(value))
        elif not flag and ':=' in value:
            raise ArgumentsRefused(_flagless(value))
    return CommandLine(entries)


def _flagless(rule):
    """Return the refusal of a rule given without its flag (``run_node.sh max_velocity:=1.6``)."""
    name = rule.partition(':=')[0]
    remap = name.startswith('__') or any(mark in name for mark in '/~')
    flag, what = ('-r', 'a remap') if remap else ('-p', 'a parameter')
    return f'{rule} needs a flag before it: {what} is {flag} {rule}'


def _ros_arguments(argv):
    """Yield ``(flag, value)`` inside the ``--ros-args`` of ``argv``.

    A valued flag with its value, and ``('', argument)`` for an argument that is neither
    (a flag without a value, or what rcl will find unknown).
    """
    inside = False
    arguments = iter(argv)
    for argument in arguments:
        if argument == '--ros-args':
            inside = True
        elif inside and argument == '--':
            inside = False
        elif inside and argument in _VALUED_FLAGS:
            value = next(arguments, None)
            if value is not None:  # rcl refuses a trailing flag itself
                yield argument, value
        elif inside:
            yield '', argument


def _rule(source, rule):
    """Return ``(pattern, Override)`` of a ``-p`` rule ``[node:]name:=value``."""
    target, separator, text = rule.partition(':=')
    node, colon, name = target.rpartition(':')
    if not separator or not name:
        raise ArgumentsRefused(f'{source}: not a parameter rule name:=value')
    try:
        document = yaml.compose(text)
    except yaml.YAMLError as error:
        raise ArgumentsRefused(f'{source}: cannot read {text!r} ({_first_line(error)})',
                               name) from None
    try:
        parameter = typed(name, document)
    except ValueError as error:
        raise ArgumentsRefused(f'{source}: cannot read {text!r} ({error})', name) from None
    return (node or '/**'), Override(parameter, source)


def _file(path):
    """Return ``[(pattern, Override)]`` of every parameter of the params file at ``path``."""
    try:
        with open(path, encoding='utf-8') as file:
            document = yaml.compose(file)
        if document is None:
            return []
        if not isinstance(document, yaml.MappingNode):
            raise ValueError('not a mapping of node names')
        return [(pattern, Override(parameter, path))
                for pattern, block in _blocks(document, ())
                for parameter in _parameters(block, '')]
    except OSError as error:
        raise ArgumentsRefused(f'--params-file {path}: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ArgumentsRefused(f'--params-file {path}: not YAML ({_first_line(error)})') from None
    except ValueError as error:
        raise ArgumentsRefused(f'--params-file {path}: {error}',
                               getattr(error, 'name', '')) from None


def _key(node):
    """Return the text of a mapping key (ValueError for a list or mapping as a key)."""
    if not isinstance(node, yaml.ScalarNode):
        raise ValueError(f'a key that is no name (line {node.start_mark.line + 1})')
    return node.value


def _blocks(mapping, names):
    """Yield ``(node-name pattern, ros__parameters mapping)`` under the keys ``names``."""
    for key, value in mapping.value:
        if _key(key) == 'ros__parameters' and names:
            if isinstance(value, yaml.MappingNode):
                yield '/'.join(names), value
        elif isinstance(value, yaml.MappingNode):
            yield from _blocks(value, (*names, _key(key)))


def _parameters(mapping, prefix):
    """Yield the Parameters of a ros__parameters mapping, nested keys joined by '.'."""
    for key, value in mapping.value:
        name = prefix + _key(key)
        if isinstance(value, yaml.MappingNode):
            yield from _parameters(value, name + '.')
            continue
        try:
            yield typed(name, value)
        except ValueError as error:
            refused = ArgumentsRefused(f'{name}: {error} (line {value.start_mark.line + 1})',
                                       name)
            raise refused from None


def typed(name, node):
    """Return the Parameter ``name`` a YAML node (of ``yaml.compose``) gives, typed as rcl does.

    A scalar: quoted, a string; else a bool word, then what C's ``strtol`` (base 0: ``0x1A``,
    ``010`` octal) reads whole within int64, then what ``strtod`` reads whole and finite
    (``1e5``, ``.5``, ``inf``, ``0x1p3``; ``1e999`` overflows and stays a string), else a
    string. A list: of values of one type (``[0, 3.5]`` mixes integers and doubles); empty,
    or no value at all (``-p x:= ``), it is NOT_SET, as rcl sets nothing.

    :raises ValueError: for what rcl refuses (a mapping, a mixed list, an empty scalar), and
        for a list of lists, which rcl refuses in a file and in a ``-p`` reads as its last
        inner list (``[[1], [2]]`` is [2])
    """
    if node is None:
        return Parameter(name, Parameter.Type.NOT_SET, None)
    if isinstance(node, yaml.ScalarNode):
        return Parameter(name, *_scalar(node))
    if isinstance(node, yaml.MappingNode):
        raise ValueError('a mapping is no parameter value')
    items = [_scalar(item) if isinstance(item, yaml.ScalarNode) else _no_value(item)
             for item in node.value]
    if not items:
        return Parameter(name, Parameter.Type.NOT_SET, None)
    kinds = {kind for kind, _ in items}
    if len(kinds) > 1:
        raise ValueError('every value of a list must have one type, not '
                         + ' and '.join(sorted(kind.name.lower() for kind in kinds)))
    return Parameter(name, _ARRAYS[kinds.pop()], [value for _, value in items])


def _no_value(node):
    """Raise the ValueError of a list or mapping inside a list."""
    raise ValueError(f'a list holds values only, not lists or mappings (line '
                     f'{node.start_mark.line + 1})')


def _scalar(node):
    """Return ``(type, value)`` of a YAML scalar node by rcl_yaml_param_parser's get_value."""
    text = node.value
    if node.style in ("'", '"'):
        return Parameter.Type.STRING, text
    if not text:
        raise ValueError('no value')
    if text in _TRUE or text in _FALSE:
        return Parameter.Type.BOOL, text in _TRUE
    integer = _c_integer(text)
    if integer is not None:
        return Parameter.Type.INTEGER, integer
    double = _YAML_SPECIALS.get(text, _c_double(text))
    if double is not None:
        return Parameter.Type.DOUBLE, double
    return Parameter.Type.STRING, text


def _c_integer(text):
    """Return the int64 C's ``strtol(text, &end, 0)`` reads from all of ``text``, or None."""
    match = _C_INTEGER.fullmatch(text)
    if match is None:
        return None
    sign, digits = match.groups()
    base = 16 if digits[1:2] in ('x', 'X') else 8 if digits.startswith('0') else 10
    value = int(sign + digits[2:] if base == 16 else sign + digits, base)
    return value if value in _INT64 else None  # out of range: ERANGE, not an integer


def _c_double(text):
    """Return the double C's ``strtod`` reads from all of ``text`` without ERANGE, or None."""
    match = _C_DOUBLE.fullmatch(text)
    if match is None:
        return None
    sign = -1.0 if match.group(1) == '-' else 1.0
    if match['inf'] or match['nan']:
        return sign * float('inf' if match['inf'] else 'nan')
    value = float.fromhex(match['hex']) if match['hex'] else float(match['dec'])
    if value == float('inf') or (value < _SMALLEST_NORMAL and Fraction(value) != _exact(match)):
        return None  # overflow, or underflow that loses digits: ERANGE, rcl keeps the text
    return sign * value


def _exact(match):
    """Return the exact value (a Fraction) of the number a :data:`_C_DOUBLE` match reads."""
    if match['dec']:
        return Fraction(match['dec'])
    mantissa, _, exponent = match['hex'][2:].lower().partition('p')
    whole, _, fraction = mantissa.partition('.')
    return Fraction(int(whole + fraction, 16), 16 ** len(fraction)) * Fraction(2) ** int(
        exponent or 0)


def _first_line(error):
    """Return the first line of a YAML error's text."""
    return str(error).strip().splitlines()[0]


def init(args=None, context=None, **kwargs):
    """Read the ROS arguments of ``args`` (None: ``sys.argv``), then ``rclpy.init`` with them.

    The :class:`CommandLine` read is kept for ``context`` (None: rclpy's default):
    :func:`command_line` gives it back.

    :param kwargs: more of ``rclpy.init``'s keywords
    :raises ArgumentsRefused: before rclpy is initialised, for a value rcl cannot read
    """
    import rclpy
    argv = list(sys.argv if args is None else args)
    line = read(argv)
    context = rclpy.get_default_context() if context is None else context
    rclpy.init(args=argv, context=context, **kwargs)
    _READ[context] = line


def command_line(context):
    """Return the :class:`CommandLine` :func:`init` read for ``context``, or None."""
    return _READ.get(context)
