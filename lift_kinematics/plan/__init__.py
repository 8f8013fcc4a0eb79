"""The math: Peters' closed-form journeys and everything computed from them.

Rest-to-rest journeys, motion from a moving state, arrival times, trajectory knots, journey-
time tables, floors, door times and the library's defaults. numpy only: nothing here imports
another room of the package (no ROS, no car rules).
"""
