# One set-point of the lift car's reference motion, streamed at the node's publish rate.

std_msgs/Header header                      # stamp: time of this set-point on the node clock; frame_id: the shaft frame
uint32 journey_id                           # journey this set-point belongs to (0 before any journey)
builtin_interfaces/Duration time_from_start # time since the journey start (s)
float64 jerk                                # J(t) (m/s^3, signed, up positive)
float64 acceleration                        # A(t) (m/s^2, signed, up positive)
float64 velocity                            # V(t) (m/s, signed, up positive)
float64 distance                            # D(t): distance travelled in this journey (m, signed)
float64 position                            # absolute reference position of the car (m): journey start position + distance
