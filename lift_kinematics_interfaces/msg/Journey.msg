# Announcement of one motion the reference stream follows, published once as it starts, before
# its first set-point on ~/reference: a ~/plan_journey journey started with start: true, a
# goal, a re-target, a cancel's motion or a ~/stop. It holds all the library needs to rebuild
# the motion exactly, with t = the time since header.stamp (s):
#   JOURNEY                 plan_journey(distance, limits); position = start_position + D(t)
#   GOAL, RETARGET, CANCEL  plan_move(start state, target_position, limits)
#   STOP                    plan_stop(start state, limits), which ends at target_position
# The start state is the reference of the motion it replaces at header.stamp, exactly (or
# rest where the car rests), so the stream is continuous across every re-target.

# kind values (0 is never sent)
uint8 JOURNEY=1   # a ~/plan_journey journey started with start: true (from rest)
uint8 GOAL=2      # a ~/go_to_floor goal taken while the car was at rest
uint8 RETARGET=3  # a goal taken while the car moved: it replaces the motion the car was on
uint8 CANCEL=4    # a canceled goal: to the next stoppable floor, under the goal's limits
uint8 STOP=5      # ~/stop: the shortest jerk-limited stop, under the ratings

std_msgs/Header header      # stamp: the motion's start on the node clock; frame_id: the shaft frame
uint32 journey_id           # id of this motion, as on ~/reference: the stream's counter (1, 2, ...)
uint8 kind                  # JOURNEY, GOAL, RETARGET, CANCEL or STOP
string goal_floor           # GOAL, RETARGET: the goal's floor; CANCEL: the floor it stops at; JOURNEY, STOP: ''
float64 start_position      # absolute position at the start (m, up positive)
float64 start_velocity      # velocity at the start (m/s, signed, up positive; 0 from rest)
float64 start_acceleration  # acceleration at the start (m/s^2, signed, up positive; 0 from rest)
float64 target_position     # absolute position where the motion ends at rest (m)
float64 distance            # JOURNEY: d as asked (target_position = start_position + d); else target_position - start_position (m, signed)
float64 max_velocity        # v: velocity limit used (m/s)
float64 max_acceleration    # a: acceleration limit used (m/s^2)
float64 max_jerk            # j: jerk limit used (m/s^3)
# The four jerks and the deceleration limit used (issue 24): each the value the motion used,
# equal to max_jerk / max_acceleration where it has one jerk (absent from an older node's bags).
float64 jerk_start          # j1: jerk raising the acceleration from rest (m/s^3)
float64 jerk_end_accel      # j2: jerk ending the acceleration at the peak speed (m/s^3)
float64 jerk_start_decel    # j3: jerk starting the deceleration (m/s^3)
float64 jerk_stop           # j4: jerk ending the deceleration at the stop (m/s^3)
float64 max_deceleration    # b: deceleration limit used (m/s^2)
string condition            # the paper's case "A", "B" or "C" of a motion from rest (start velocity and acceleration 0); '' from a moving state
float64 journey_time        # duration of the motion: from header.stamp to rest (s)
float64 peak_velocity       # from rest: the journey's largest speed (m/s, >= 0); 0 when condition is ''
float64 peak_acceleration   # from rest: the journey's largest |A| (m/s^2, >= 0); 0 when condition is ''
float64[] switch_times      # end of each phase since the start (s): from rest the paper's t1..t7 / t1..t6 / t1..t4, else the motion's phases of non-zero length; last = journey_time
