"""QoS of the node's topics: its publishers' profiles and the recorder's subscriptions.

Defined once here for the node, the recorder and the tests (imports rclpy).
"""

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Event callbacks of the node's publishers: none. rclpy's defaults (a warning when a
# subscriber with an incompatible QoS or type appears) are two event handlers per publisher,
# which the node's executor adds to its wait set at every spin.
NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)

# The set-point stream: reliable, so a recorder or checker on the same host sees every message;
# volatile, because a late subscriber wants the current set-point, not old ones; depth 10
# rides out a short stall of a subscriber without blocking the node.
REFERENCE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# One message per motion the stream follows (journey, goal, re-target, cancel, stop):
# transient local, so a subscriber or recorder that joins late still receives the latest
# (up to 10) announcements.
JOURNEY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# ~/joint_trajectory, one message per motion that starts: transient local, depth 1, so a
# controller that starts late gets the latest motion, not older ones it would reject as ended.
TRAJECTORY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# ~/plan_journey: keep all requests and all responses (rclpy's default, services_default,
# keeps the last 10 of each). Requests: a burst of more than 10 concurrent calls would lose
# the oldest unseen (measured: 12 of a burst of 50 answered). Responses: Fast DDS sends every
# response to every client of the service; a client descheduled before it took its answer
# lost it for good once 10 newer responses had gone out (the rare loss under load; the
# tests reproduce both). The cost: each answer is held until every client's reader has
# acknowledged it or left (a dead client when its participant's lease expires, 20 s by
# default), so a stalled client makes the node hold the answers sent meanwhile.
SERVICE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# The recorder's subscriptions match those publishers; a deeper history than the stream's 10
# lets the recorder ride out a longer stall before DDS drops anything.
RECORD_STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100,
    reliability=REFERENCE_QOS.reliability, durability=REFERENCE_QOS.durability)
# The measured car's joint states and an accelerometer come faster (a simulator at 500 Hz of
# sim time and a real-time factor of 5 sends 2500 a wall second): depth 5000 rides out a
# 2 s stall of a loaded recorder there, where 100 lost the samples of 40 ms (issue 25).
RECORD_SENSOR_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=5000,
    reliability=REFERENCE_QOS.reliability, durability=REFERENCE_QOS.durability)
RECORD_JOURNEY_QOS = JOURNEY_QOS
# Reliable and transient local as published (a recorder started mid-motion gets that
# motion's trajectory); depth 10, so motions that start in quick succession (a goal, then a
# preempting one) all wait for the recorder, as on ~/journey.
RECORD_TRAJECTORY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=TRAJECTORY_QOS.reliability, durability=TRAJECTORY_QOS.durability)
# ~/car_state as published (reliable, volatile); depth 100, as the stream's, so a stalled
# recorder loses no door transition.
RECORD_CAR_STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100,
    reliability=REFERENCE_QOS.reliability, durability=REFERENCE_QOS.durability)

# Open-RMF's /lift_requests: reliable with RMF's depth of 100, but volatile where RMF's
# supervisor publishes transient local: a (re)started lift must not act on the up to 100 stale
# requests that history holds, and a fleet that holds or wants the lift re-sends its request
# every second and on every LiftState, so it is served within a second.
LIFT_REQUEST_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# /lift_states: reliable (RMF's supervisor subscribes reliable, volatile, depth 100).
LIFT_STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
