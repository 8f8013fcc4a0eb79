# Example ride-quality limits (lift-kinematics ride-quality BAG --limits this-file).
# Not a standard's limits: ISO 18738-1 sets none. A manufacturer's published figures for one
# product.
source: >-
  TK Elevator "synergy" factsheet (1 m/s, citing ISO 18738:2003): lateral peak-to-peak
  <= 10 mg, vertical peak-to-peak <= 15 mg (as gathered in docs/ride_quality.md)
limits:
  vibration.x.max_peak_to_peak: 10 mg
  vibration.y.max_peak_to_peak: 10 mg
  vibration.z.max_peak_to_peak: 15 mg
