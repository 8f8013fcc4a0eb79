# The compiled quick path's signature (_quick_plan.c), for the static type check: the same as
# lift_kinematics.plan.journey._full_speed_journey_python's (and the four-jerk twin's, and
# rest_journey's: both in one call, as _rest_journey_python); and
# Journey.sample's loop (journey._sample_python's arithmetic), writing into out.

from typing import Callable

from lift_kinematics.plan.journey import FourJerkJourney, Journey, LiftLimits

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
