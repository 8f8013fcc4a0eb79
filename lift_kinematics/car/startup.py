"""Where the car rests at start-up, from ``initial_floor``, ``start_position``, the measured car.

ROS-free: the node's start-up rules, tested in process.

- With a measured car (``measured_joint_states`` on) the measured car decides: a
  ``start_position`` given is refused; until the first measurement the car waits at
  ``initial_floor`` (else the lowest floor, else 0 m), which the first measurement replaces,
  with a warning if it is not level there (:func:`ignored_initial_floor`).
- Otherwise the car rests at ``initial_floor``; a ``start_position`` given too must be its
  height. With ``initial_floor`` '' it rests at ``start_position``, which must be given if
  the car has floors (with none, the shaft is unbounded and its default will do).

The node turns a :class:`StartupError` into its own refusal to start. Positions in m.
"""

from lift_kinematics.plan.floors import Floors


class StartupError(ValueError):
    """Start-up settings the car cannot start with; the text says why and what to give."""


def start_position(floors: Floors, initial_floor: str, start_position: float, given: bool,
                   measured: bool) -> float:
    """Return where the car rests at start-up (m), or raise :class:`StartupError`.

    :param floors: the building's floors (empty: an unbounded shaft)
    :param initial_floor: the floor to start at, '' for none
    :param start_position: the parameter's value (m): given at start-up, or its default
    :param given: whether ``start_position`` was given at start-up
    :param measured: whether a measured car decides where the car is
    :raises StartupError: for an unknown ``initial_floor``, a ``start_position`` given with a
        measured car or at another height than ``initial_floor``, or neither given for a car
        with floors
    """
    height = 0.0
    if initial_floor:
        try:
            height = floors.height(initial_floor)
        except ValueError as error:
            raise StartupError(f'initial_floor: {error}') from None
    if measured:  # the measured car decides; inside the shaft until then
        if given:
            raise StartupError('start_position is refused with measured_joint_states: the '
                               'measured car decides where the car is')
        return height if initial_floor else floors.bounds[0] if floors else 0.0
    if initial_floor:
        if given and start_position != height:
            raise StartupError(
                f'start_position {start_position!r} m and initial_floor {initial_floor!r} '
                f"({height!r} m) disagree: give one of them (initial_floor:='' to start at "
                'start_position)')
        return height
    if floors and not given:
        raise StartupError("initial_floor is '' and start_position is not given: say where "
                           'the car rests at start-up')
    return start_position


def ignored_initial_floor(floors: Floors, initial_floor: str, position: float,
                          tolerance: float) -> str:
    """Return the warning that ``initial_floor`` is ignored, or '' if the car is level there.

    :param position: where the first measurement puts the car (m)
    :param tolerance: levelling_tolerance (m): within it, the car is at ``initial_floor``
    """
    if not initial_floor:
        return ''
    height = floors.height(initial_floor)
    if abs(position - height) <= tolerance:
        return ''
    return (f'initial_floor {initial_floor!r} ({height!r} m) is ignored: the measured car is '
            f'at {position!r} m')
