# The compiled quick path's signature (_quick_plan.c), for the static type check: the same as
# lift_kinematics.plan.journey._full_speed_journey_python's.

from lift_kinematics.plan.journey import Journey

def full_speed_journey(journey_type: type[Journey], distance: object, limits: object,
                       /) -> Journey | None: ...
