# The compiled quick path's signature (_quick_plan.c), for the static type check: the same as
# lift_kinematics.plan.journey._full_speed_journey_python's (and the four-jerk twin's, and
# rest_journey's: both in one call, as _rest_journey_python); and
# Journey.sample's loop (journey._sample_python's arithmetic), writing into out; and
# plan_move's scalar core (move._solve_piece_python, _move_phases_python, _stop_phases_python)
# and plan_move and plan_stop themselves (move._plan_move_python, _plan_stop_python), the
# Motion's packed phases they make, and MotionState.__new__ (move._new_state_python).

from typing import Any, Callable

from lift_kinematics.plan.journey import FourJerkJourney, Journey, LiftLimits
from lift_kinematics.plan.move import Motion, MotionState

def full_speed_journey(journey_type: type[Journey], distance: object, limits: object,
                       /) -> Journey | None: ...

def four_jerk_journey(journey_type: type[FourJerkJourney], distance: object, limits: object,
                      /) -> FourJerkJourney | None: ...

def rest_journey(journey_type: type[Journey], four_jerk_type: type[FourJerkJourney],
                 distance: object, limits: object, /) -> Journey | FourJerkJourney | None: ...

def plan_journey(distance: float, limits: LiftLimits) -> Journey | FourJerkJourney: ...

def bind_plan_journey(journey_type: type[Journey], four_jerk_type: type[FourJerkJourney],
                      reference: Callable[[float, LiftLimits], Journey | FourJerkJourney],
                      /) -> None: ...

def sample(times: object, boundaries: object, jerks: object, starts: object, pieces: object,
           out: object, /) -> None: ...

def solve_piece(kind: int, x_low: float, x_high: float, gap_low: float, gap_high: float,
                v0: float, a0: float, distance: float, a: float, j: float,
                k: float) -> tuple[float, float, float, float]: ...

def move_phases(p0: float, v0: float, a0: float, target: float, v: float, a: float,
                j: float) -> list: ...

def stop_phases(v0: float, a0: float, v: float, a: float, j: float) -> tuple[float, list]: ...

def bind_move(solve_piece: Callable[..., tuple[float, float, float, float]],
              move_phases: Callable[..., list], stop_phases: Callable[..., tuple[float, list]],
              /) -> None: ...

def plan_move(state: MotionState, target: float, limits: LiftLimits) -> Motion: ...

def plan_stop(state: MotionState, limits: LiftLimits) -> Motion: ...

def bind_plan_move(motion_state: type[MotionState], motion: type[Motion],
                   lift_limits: type[LiftLimits], plan_move: Callable[..., Motion],
                   plan_stop: Callable[..., Motion],
                   motion_state_new: Callable[..., MotionState], /) -> None: ...

def unpack_phases(packed: bytes, /) -> list: ...

def new_state(cls: type[MotionState], position: float, velocity: float,
              acceleration: float) -> MotionState: ...

def four_jerk_root(on_vp: bool, v0: float, a0: float, distance: float, lo: float, hi: float,
                   f_lo: float, f_hi: float, frame: Any, /) -> float: ...

def bind_four_jerk_root(reference: Callable[..., float], /) -> None: ...
