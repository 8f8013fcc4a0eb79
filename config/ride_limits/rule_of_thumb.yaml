# Example ride-quality limits (lift-kinematics ride-quality BAG --limits this-file).
# A rule of thumb of drive tuning guides, not a standard (ISO 18738-1 sets no limits).
source: >-
  drive tuning guides' rule of thumb: jerk < 2 m/s^3, acceleration < 1 m/s^2 (as gathered
  in docs/ride_quality.md)
limits:
  max_jerk: 2.0
  max_acceleration: 1.0
  max_deceleration: 1.0
