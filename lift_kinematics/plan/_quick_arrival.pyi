# The compiled loop's signature (_quick_arrival.c), for the static type check: the cases of
# lift_kinematics.plan.arrival._arrival_times_python (the reference), written into out.

def arrivals(position: object, velocity: object, acceleration: object, target: object,
             limits: tuple[float, ...], out: object, /) -> int: ...
