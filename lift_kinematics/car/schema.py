"""A node parameter as one row of a declarative table: its type, default, range and rules.

ROS-free, as generate_parameter_library's YAML is for ros2_controllers: a node's table
(``{name: Spec}``: the lift node's is :mod:`lift_kinematics.car.parameters`) is the one
source from which the node declares its parameters and checks every change
(:mod:`lift_kinematics.ros.parameters`), the car's controller reads its rules, and the config
file and the docs are checked. A row is checked as it is made (a default of another type, a
range on a string, ... raise ValueError at import).

Who applies a change (:attr:`Spec.applies`), handed its share in this order (APPLIERS):

- CAR: the car's controller (:mod:`lift_kinematics.car.controller`), first: it checks the
  car's state (:attr:`Spec.refused_while`) and applies all of its share or none, or refuses;
- NODE: the node itself (the frame of its messages, the measured joint, a log line);
- OUTPUTS: the standard outputs (:mod:`lift_kinematics.ros.outputs`);
- STREAM: the stream's timer.

A row nobody applies (``applies=STARTUP``) is read once, at start-up: it is read-only.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional

CAR, NODE, OUTPUTS, STREAM = 'the car', 'the node', 'the outputs', 'the stream'
APPLIERS = (CAR, NODE, OUTPUTS, STREAM)  # the order a change is handed to them
STARTUP = ()  # applied by nobody after start-up: read-only
# States of the car in which a change is refused (checked by the car's controller).
CAR_MOVES, DOOR_MOVES = 'the car moves', 'the door moves'
# The types of generate_parameter_library, by the Python type of their values (lists: of
# their items).
TYPES = {'bool': bool, 'int': int, 'double': float, 'string': str,
         'string_array': str, 'double_array': float}
# What a value of each type is, in words for a person who gave another, and advice.
_NEEDS = {
    'bool': ('a bool', 'true or false'), 'int': ('an integer', ''), 'double': ('a double', ''),
    'string': ('a string', "quote one that reads as a number or a bool: '1'"),
    'string_array': ('a list of strings', "quote names such as '1'"),
    'double_array': ('a list of doubles', 'write 3.0, not 3, beside 3.5')}


@dataclass(frozen=True, kw_only=True)
class Spec:
    """One parameter: how it is typed, declared, checked, documented and applied."""

    type: str  # a key of TYPES
    default: object  # of that type (a whole number is not a double: write 1.0)
    description: str  # what it is, without its unit or range
    applies: tuple  # who applies a change (APPLIERS); STARTUP: read once, read-only
    unit: str = ''  # SI, e.g. 'm/s^2'; '' for none
    low: Optional[float] = None  # the closed range [low, high], given together
    high: Optional[float] = None
    low_open: bool = False  # the range is (low, high]: "> 0" (a closed range cannot say it)
    not_empty: bool = False  # a string that must not be ''
    check: Optional[Callable] = None  # check(name, value) raises TypeError or ValueError
    refused_while: str = ''  # CAR_MOVES, DOOR_MOVES or '': when the car refuses a change
    in_config: bool = True  # config/lift_kinematics.yaml gives it

    def __post_init__(self):
        """Refuse a row that contradicts itself (ValueError)."""
        if self.type not in TYPES:
            raise ValueError(f'type {self.type!r} is not one of {tuple(TYPES)}')
        if not _of_type(self.type, self.default):
            raise ValueError(f'default {self.default!r} is not a {self.type}')
        if (self.low is None) != (self.high is None):
            raise ValueError('a range needs both low and high')
        if self.low is not None and self.type not in ('int', 'double'):
            raise ValueError(f'a range on a {self.type}')
        if self.low_open and self.low is None:
            raise ValueError('low_open without a range')
        if self.not_empty and self.type != 'string':
            raise ValueError(f'not_empty on a {self.type}')
        if not set(self.applies) <= set(APPLIERS):
            raise ValueError(f'applies {self.applies!r}: not all of {APPLIERS}')
        if self.refused_while not in ('', CAR_MOVES, DOOR_MOVES):
            raise ValueError(f'refused_while {self.refused_while!r}')
        if self.refused_while and CAR not in self.applies:
            raise ValueError('refused_while needs the car among who applies it')

    @property
    def read_only(self):
        """Whether it is read once, at start-up (nobody applies a change)."""
        return not self.applies

    def needs(self):
        """Return the type its value needs in words, the unit and advice: 'a double (m/s)'."""
        words, advice = _NEEDS[self.type]
        notes = '; '.join(filter(None, (self.unit, advice)))
        return f'{words} ({notes})' if notes else words

    def constraints(self):
        """Return the rules of a value in words ('> 0, ≤ 100; refused while the car moves')."""
        rules = []
        if self.low is not None:
            low, high = _number(self.low), _number(self.high)
            rules.append(f'> {low}, ≤ {high}' if self.low_open else f'{low} – {high}')
        elif self.type == 'double':
            rules.append('finite')
        if self.not_empty:
            rules.append('not empty')
        text = ', '.join(rules)
        if self.refused_while:
            text += f'{"; " if text else ""}refused while {self.refused_while}'
        return text

    def refusal(self, name, value):
        """Return why ``name`` may never be ``value`` (rules a closed range cannot say), or ''.

        The value has the row's type (rclpy checked it): > low for ``low_open``, a double
        finite, a ``not_empty`` string not '', then :attr:`check`.
        """
        if self.low_open and not value > self.low:
            return f'{name} must be > {_number(self.low)}, got {value!r}'
        if self.type == 'double' and not math.isfinite(value):
            return f'{name} must be finite, got {value!r}'
        if self.not_empty and not value:
            return f'{name} must not be empty'
        if self.check is not None:
            try:
                self.check(name, value)
            except (TypeError, ValueError) as error:
                return str(error)
        return ''


def _of_type(type_name, value):
    """Return whether ``value`` is a value of generate_parameter_library's ``type_name``."""
    python = TYPES[type_name]

    def one(item):
        return type(item) is python  # a bool is no int, an int no double

    if type_name.endswith('_array'):
        return isinstance(value, list) and all(one(item) for item in value)
    return one(value)


def _number(value):
    """Return a range end as people write it: 0, 1000, 100,000, 0.5, 0.0001."""
    if float(value).is_integer() and abs(value) < 1e15:
        return f'{int(value):,}' if abs(value) >= 10000 else str(int(value))
    return f'{value:g}'
