"""A node's parameters in rclpy, from its table (rows: :class:`lift_kinematics.car.schema.Spec`).

:class:`NodeParameters` is the whole mechanism, the same for both nodes:

- the overrides: rclpy's (``Node._parameter_overrides``, which rcl filled from the params
  files and ``-p``), each replaced by the command line's own last word on it where
  :func:`lift_kinematics.ros.arguments.init` read the command line (rcl drops a value of
  another type given after the first, and more: see that module); one of the wrong type for
  its row (a whole number is right for a double) ends the node (:class:`StartupRefused`: one
  line naming the parameter, the value, where it came from and the type it needs), and so does
  one that names no parameter of the node (naming the nearest one);
- declaration: each row with a ParameterDescriptor (:func:`descriptor`: its range, which
  rclpy checks on every set, the read-only flag, the description with the unit and the other
  rules as ``additional_constraints``) and its override or default; a whole number given for a
  double (``-p max_velocity:=3``, a YAML ``3``; for a list of doubles ``[0, 3, 6]``) is taken
  as that double, and an empty list leaves a list unset (rclpy's reading of ``[]``);
- a whole number set for a double (``ros2 param set ... max_velocity 3``) is made a double
  before rclpy checks type and range (a pre-set callback);
- the node's one on-set callback: each change checked against its row (what a closed range
  cannot say: > 0, finite, not empty, a row's own check), then handed, by who the row says
  applies it, to the appliers the node gave (:meth:`NodeParameters.apply_with`), in the
  order of :data:`~lift_kinematics.car.schema.APPLIERS`: the car first, which may refuse
  (then nothing is applied and rclpy keeps the old values). A refusal comes back as
  SetParametersResult's reason; an unexpected error is logged with its traceback and
  refused as an internal error, and the node goes on. Names outside the table (rclpy's own,
  such as ``use_sim_time``) pass.

While the parameters are declared no applier is given yet: values are only checked.
"""

import difflib
import traceback

from lift_kinematics.car.schema import APPLIERS
from lift_kinematics.ros.arguments import command_line, Override
from lift_kinematics.ros.run import StartupRefused
from rcl_interfaces.msg import FloatingPointRange, IntegerRange
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter

# The Parameter type of each row type (car/schema.py's TYPES).
ROW_TYPES = {'bool': Parameter.Type.BOOL, 'int': Parameter.Type.INTEGER,
             'double': Parameter.Type.DOUBLE, 'string': Parameter.Type.STRING,
             'string_array': Parameter.Type.STRING_ARRAY,
             'double_array': Parameter.Type.DOUBLE_ARRAY}
# The overrides' types a double or a list of doubles takes too: whole numbers.
_WHOLE = {'double': Parameter.Type.INTEGER, 'double_array': Parameter.Type.INTEGER_ARRAY}
# What an override of each type is, in words.
_GIVEN = {Parameter.Type.BOOL: 'the bool', Parameter.Type.INTEGER: 'the integer',
          Parameter.Type.DOUBLE: 'the double', Parameter.Type.STRING: 'the string',
          Parameter.Type.BOOL_ARRAY: 'the list of bools',
          Parameter.Type.INTEGER_ARRAY: 'the list of integers',
          Parameter.Type.DOUBLE_ARRAY: 'the list of doubles',
          Parameter.Type.STRING_ARRAY: 'the list of strings',
          Parameter.Type.NOT_SET: 'no value'}


def descriptor(spec):
    """Return a new ParameterDescriptor of row ``spec`` (rclpy checks its range on every set)."""
    description = f'{spec.description} ({spec.unit})' if spec.unit else spec.description
    result = ParameterDescriptor(description=description, read_only=spec.read_only,
                                 additional_constraints=spec.constraints())
    if spec.type == 'int' and spec.low is not None:
        result.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high, step=1)]
    elif spec.low is not None:
        result.floating_point_range = [FloatingPointRange(
            from_value=spec.low, to_value=spec.high, step=0.0)]
    return result


def _as_doubles(value):
    """Return a whole number, or a list of them, as double(s)."""
    return [float(x) for x in value] if isinstance(value, list) else float(value)


def wrong_type(name, spec, override):
    """Return why ``override`` is of the wrong type for row ``spec``, in one line, or ''."""
    given = override.parameter
    fits = (ROW_TYPES[spec.type], _WHOLE.get(spec.type))
    if given.type_ in fits or (given.type_ == Parameter.Type.NOT_SET
                               and spec.type.endswith('_array')):
        return ''
    value = '' if given.value is None else f' {given.value!r}'
    return f'{name} must be {spec.needs()}: {override.source} gives {_GIVEN[given.type_]}{value}'


def overrides(node):
    """Return ``{name: Override}`` of ``node``: rclpy's, each replaced by the command line's.

    The command line's is the one :func:`lift_kinematics.ros.arguments.init` read for the
    node's context (none, e.g. for a node of a test's context: rclpy's alone).
    """
    found = {name: Override(parameter, 'an override')
             for name, parameter in node._parameter_overrides.items()}
    line = command_line(node.context)
    if line is not None:
        found.update(line.overrides(node.get_fully_qualified_name()))
    return found


class NodeParameters:
    """The parameters of ``node`` declared from ``table`` ({name: Spec}); see the module.

    :raises StartupRefused: for an override of the wrong type or of no parameter of the node
    :raises rclpy.exceptions.ParameterException: if rclpy or the table refuses an override
    """

    def __init__(self, node, table):
        """Check the overrides, declare every row of ``table`` on ``node``, take its callbacks."""
        self._node = node
        self._table = table
        self._doubles = frozenset(name for name, spec in table.items() if spec.type == 'double')
        self._appliers = {}
        given = overrides(node)
        self._check(given)
        node.add_pre_set_parameters_callback(self._whole_numbers_as_doubles)
        node.add_on_set_parameters_callback(self._on_set)
        for name, spec in table.items():
            self._declare(name, spec, given.get(name))

    def apply_with(self, who, callback):
        """Hand ``who``'s share of each change from now on to ``callback``.

        :param who: one of :data:`~lift_kinematics.car.schema.APPLIERS`
        :param callback: takes ``{name: value}`` (the names whose row ``who`` applies, those
            of this change only) and returns '' or why it refuses: only the car may refuse,
            applying all of its share or none, since it is handed a change first
        """
        self._appliers[who] = callback

    def _check(self, given):
        """Refuse an override of the wrong type, or of no parameter of the node.

        rclpy's own parameters (``use_sim_time``, declared before the table's) are checked
        against their type and given the command line's value where rcl's differs.

        :raises StartupRefused: saying which, from where, and what it needs (or the nearest
            name)
        """
        node = self._node
        for name, override in given.items():
            if name in self._table:
                reason = wrong_type(name, self._table[name], override)
            elif node.has_parameter(name):
                reason = self._take_own(name, override)
            else:
                nearest = difflib.get_close_matches(
                    name, [*self._table, *node._parameters], n=1, cutoff=0.0)
                reason = (f'unknown parameter {name} ({override.source}): did you mean '
                          f'{nearest[0]}? (--help lists them all)')
            if reason:
                raise StartupRefused(reason)

    def _take_own(self, name, override):
        """Give rclpy's own parameter ``name`` the command line's value; return why not, or ''."""
        current = self._node.get_parameter(name)
        given = override.parameter
        if given.type_ != current.type_:
            return (f'{name} must be of the type of its default {current.value!r}: '
                    f'{override.source} gives {_GIVEN[given.type_]} {given.value!r}')
        if given.value != current.value:
            self._node.set_parameters([given])
        return ''

    def _declare(self, name, spec, override):
        """Declare ``name`` with its override (checked: :meth:`_check`) or its default.

        rclpy would take its own reading of the override (``Node._parameter_overrides``), so
        it is ignored: the value is given. A whole number for a double is that double; an
        empty list (NOT_SET) declares the list unset, of its type.
        """
        value = spec.default if override is None else override.parameter.value
        if override is not None and override.parameter.type_ == _WHOLE.get(spec.type):
            value = _as_doubles(value)
        self._node.declare_parameter(name, ROW_TYPES[spec.type] if value is None else value,
                                     descriptor(spec), ignore_override=True)

    def _whole_numbers_as_doubles(self, parameters):
        """Return ``parameters`` with each INTEGER value of a double made a DOUBLE.

        A pre-set callback: it runs before rclpy checks type and range, so ``ros2 param set
        /lift_kinematics max_velocity 3`` sets 3.0, checked like any double.
        """
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.type_ == Parameter.Type.INTEGER and p.name in self._doubles else p
                for p in parameters]

    def _on_set(self, parameters):
        """Check a change against the table and hand it to who applies it (the on-set callback)."""
        try:
            changes = {p.name: p.value for p in parameters if p.name in self._table}
            reason = next(filter(None, (self._table[name].refusal(name, value)
                                        for name, value in changes.items())), '')
            for who in APPLIERS:
                if reason:
                    break
                share = {name: value for name, value in changes.items()
                         if who in self._table[name].applies}
                if share and who in self._appliers:
                    reason = self._appliers[who](share) or ''
        except Exception as error:  # noqa: B902 - the node keeps serving and streaming
            self._node.get_logger().error(f'setting parameters failed:\n{traceback.format_exc()}')
            return SetParametersResult(successful=False, reason=f'internal error: {error!r}')
        return SetParametersResult(successful=not reason, reason=reason)
