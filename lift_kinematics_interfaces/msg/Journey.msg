# Announcement of one planned journey, published once when the journey starts.

std_msgs/Header header      # stamp: journey start on the node clock; frame_id: the shaft frame
uint32 journey_id           # id of this journey (1, 2, ...)
float64 start_position      # absolute car position at the journey start (m)
float64 distance            # d: distance to travel (m, signed, up positive)
float64 max_velocity        # v: velocity limit used (m/s)
float64 max_acceleration    # a: acceleration limit used (m/s^2)
float64 max_jerk            # j: jerk limit used (m/s^3)
string condition            # the paper's case: "A", "B" or "C"
float64 journey_time        # total duration of the journey (s)
float64 peak_velocity       # largest speed reached (m/s, magnitude, >= 0)
float64 peak_acceleration   # largest acceleration reached (m/s^2, magnitude, >= 0)
float64[] switch_times      # the paper's t1..t7 / t1..t6 / t1..t4 from the journey start (s)
