"""Ideal lift kinematics (Peters): closed-form, time-optimal, jerk-limited lift motion.

The library is the subpackage ``plan`` (pure numpy); above it stand ``car`` (the ROS-free
car), ``ros`` (the node), ``sim`` (the MuJoCo car) and ``bags`` (record, check), with
``cli`` on top; arrows only run downward, and none of them is imported here. The names
below are loaded on first use (PEP 562), so importing the package is cheap:
``lift_kinematics_node``'s entry point (:mod:`lift_kinematics.ros.entry`) must run before
numpy loads.
"""

import importlib

_MODULE_OF = {
    'CONDITION_FULL_ACCELERATION': 'plan.journey', 'CONDITION_FULL_SPEED': 'plan.journey',
    'CONDITION_NEITHER': 'plan.journey', 'Journey': 'plan.journey', 'LiftLimits': 'plan.journey',
    'FourJerkJourney': 'plan.journey', 'plan_journey': 'plan.journey', 'Sample': 'plan.journey',
    'Motion': 'plan.move', 'MotionState': 'plan.move', 'plan_move': 'plan.move',
    'plan_stop': 'plan.move', 'stopping_position': 'plan.move',
    'arrival_times': 'plan.arrival', 'Arrivals': 'plan.arrival',
    'flight_time_table': 'plan.traffic', 'FlightTime': 'plan.traffic',
    'journey_time': 'plan.traffic',
}

__all__ = list(_MODULE_OF)


def __getattr__(name):
    """Import the library name ``name`` from its module on first use and keep it here."""
    if name not in _MODULE_OF:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(f'{__name__}.{_MODULE_OF[name]}'), name)
    globals()[name] = value
    return value


def __dir__():
    """List the module's names including the not yet loaded library names."""
    return sorted(set(globals()) | set(__all__))
