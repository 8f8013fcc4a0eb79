# The lift car's state for lift adapters (the vocabulary of Open-RMF's rmf_lift_msgs/LiftState),
# published on every change and at least once a second.

# motion_state values, equal to Open-RMF LiftState's MOTION_STOPPED, MOTION_UP, MOTION_DOWN.
uint8 STOPPED=0
uint8 UP=1
uint8 DOWN=2

# door_state values: the car's door (car and landing door together).
uint8 DOOR_CLOSED=0
uint8 DOOR_OPENING=1
uint8 DOOR_OPEN=2
uint8 DOOR_CLOSING=3

std_msgs/Header header        # stamp: time of this state on the node clock; frame_id: the shaft frame
string current_floor          # the floor nearest to the reference position (by height; '' with no floors)
string destination_floor      # floor where the car's current motion ends, or where it rests ('' if that is between floors)
string next_stoppable_floor   # first floor at or beyond the stopping position in the direction of travel (at rest: current_floor)
uint8 motion_state            # STOPPED, UP or DOWN: the sign of the reference velocity (at a reversal, of the acceleration)
float64 position              # absolute reference position (m, up positive)
float64 velocity              # reference velocity (m/s, signed, up positive)
uint8 door_state              # DOOR_CLOSED, DOOR_OPENING, DOOR_OPEN or DOOR_CLOSING; every transition is said in a message stamped with its exact instant
string fault                  # measured joint states on: why the node stopped or re-homed the car (tracking error, no measurements), '' when none; cleared when the car next starts a motion

# The power door (parameter door_width > 0; all 0 for the timed door). Each panel's state at
# the stamp (at a door transition: at its exact instant, so the message of an OPENING or
# CLOSING transition announces the door motion that starts then: check-bag rebuilds it from
# this state, the travel and the door limits).
float64 door_position         # m, 0 closed to door_travel
float64 door_velocity         # m/s, + opening
float64 door_acceleration     # m/s^2, + opening
float64 door_travel           # m, each panel's travel to fully open (door_width / 2 for a center door, door_width for a side door)
float64 door_max_velocity     # m/s, the door limits (parameters door_max_*)
float64 door_max_acceleration # m/s^2
float64 door_max_jerk         # m/s^3
