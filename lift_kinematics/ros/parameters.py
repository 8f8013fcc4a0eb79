"""A node's parameters in rclpy, from its table (rows: :class:`lift_kinematics.car.schema.Spec`).

:class:`NodeParameters` is the whole mechanism, the same for both nodes:

- declaration: each row with a ParameterDescriptor (:func:`descriptor`: its range, which
  rclpy checks on every set, the read-only flag, the description with the unit and the other
  rules as ``additional_constraints``); a whole number given for a double (``-p
  max_velocity:=3``, a YAML ``3``; for a list of doubles ``[0, 3, 6]``) is taken as that double;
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

import traceback

from lift_kinematics.car.schema import APPLIERS
from rcl_interfaces.msg import FloatingPointRange, IntegerRange
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter

# The overrides' types a double or a list of doubles takes: whole numbers.
_WHOLE = {'double': Parameter.Type.INTEGER, 'double_array': Parameter.Type.INTEGER_ARRAY}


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


class NodeParameters:
    """The parameters of ``node`` declared from ``table`` ({name: Spec}); see the module.

    :raises rclpy.exceptions.ParameterException: if an override is refused
    """

    def __init__(self, node, table):
        """Declare every row of ``table`` on ``node`` and take over its parameter callbacks."""
        self._node = node
        self._table = table
        self._doubles = frozenset(name for name, spec in table.items() if spec.type == 'double')
        self._appliers = {}
        node.add_pre_set_parameters_callback(self._whole_numbers_as_doubles)
        node.add_on_set_parameters_callback(self._on_set)
        for name, spec in table.items():
            self._declare(name, spec)

    def apply_with(self, who, callback):
        """Hand ``who``'s share of each change from now on to ``callback``.

        :param who: one of :data:`~lift_kinematics.car.schema.APPLIERS`
        :param callback: takes ``{name: value}`` (the names whose row ``who`` applies, those
            of this change only) and returns '' or why it refuses: only the car may refuse,
            applying all of its share or none, since it is handed a change first
        """
        self._appliers[who] = callback

    def _declare(self, name, spec):
        """Declare ``name``, taking a whole-number override of a double as that double.

        rclpy types a parameter by its default and refuses an INTEGER override of a DOUBLE
        (``-p max_velocity:=3`` would end the node). Declaration calls no pre-set callback,
        and rclpy has no public accessor for the overrides, so the override is read here
        (``Node._parameter_overrides``, filled by Node.__init__ from the ROS arguments) and
        declared as a double; the descriptor's range and the on-set callback still check it.
        """
        override = self._node._parameter_overrides.get(name)
        if override is not None and override.type_ == _WHOLE.get(spec.type):
            self._node.declare_parameter(name, _as_doubles(override.value), descriptor(spec),
                                         ignore_override=True)
        else:
            self._node.declare_parameter(name, spec.default, descriptor(spec))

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
