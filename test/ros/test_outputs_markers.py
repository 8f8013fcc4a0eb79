"""The door in the node's RViz markers (issue 15 section 1: "the markers show it"), in process.

StandardOutputs on a stand-in node (its publishers record what they are given): the car's
door is a panel on its front, as wide as the door is shut and coloured by its state, and
the car's label says the state; the door is asked for only when markers are due.
"""

from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.ros.outputs import (
    CAR_SIZE, DOOR_COLOURS, DOOR_SIZE, MARKER_PERIOD_S, NS_PER_S, StandardOutputs)
import pytest
from support.outputs_standin import NoLock, reference, StandInNode
from visualization_msgs.msg import MarkerArray


def door_of(array):
    """Return the door panel and the car label of a MarkerArray."""
    markers = {(m.ns, m.id): m for m in array.markers}
    return markers[('door', 0)], markers[('car_label', 0)]


@pytest.mark.parametrize('state, fraction', [
    (CLOSED, 0.0), (OPENING, 0.4), (OPEN, 1.0), (CLOSING, 2 / 3)])
def test_the_door_panel_is_as_wide_as_the_door_is_shut_and_coloured_by_its_state(
        state, fraction):
    outputs = StandardOutputs(StandInNode(), None, NoLock())
    panel, label = door_of(outputs.markers(reference(4.5, 7 * NS_PER_S), state, fraction))
    assert panel.scale.x == max(1.0 - fraction, 0.01) * DOOR_SIZE[0]
    assert (panel.scale.y, panel.scale.z) == DOOR_SIZE[1:]
    assert (panel.pose.position.y, panel.pose.position.z) == (
        -0.5 * CAR_SIZE[1], 4.5 + 0.5 * DOOR_SIZE[2])
    colour = panel.color
    assert (colour.r, colour.g, colour.b, colour.a) == pytest.approx(DOOR_COLOURS[state])
    assert label.text.endswith(f', door {state}')
    assert panel.header.frame_id == 'lift_shaft'


def test_open_and_closed_differ_in_colour_and_width():
    outputs = StandardOutputs(StandInNode(), None, NoLock())
    shut, _ = door_of(outputs.markers(reference(0.0, NS_PER_S), CLOSED, 0.0))
    shut = (shut.scale.x, shut.color.r, shut.color.g, shut.color.b)
    wide, _ = door_of(outputs.markers(reference(0.0, 2 * NS_PER_S), OPEN, 1.0))
    assert shut != (wide.scale.x, wide.color.r, wide.color.g, wide.color.b)
    assert wide.scale.x == 0.01 * DOOR_SIZE[0]


def test_the_tick_asks_for_the_door_only_when_markers_are_due():
    node = StandInNode()
    outputs = StandardOutputs(node, None, NoLock())
    asked = []

    def door():
        asked.append(True)
        return OPENING, 0.5

    period_ns = round(MARKER_PERIOD_S * NS_PER_S)
    for k in range(25):  # 10 ms ticks over 0.25 s: markers at 0, 0.1 and 0.2 s
        outputs.tick(reference(0.0, NS_PER_S + k * 10_000_000), door)
    arrays = node.published['~/markers']
    assert len(asked) == len(arrays) == 3
    assert all(isinstance(a, MarkerArray) for a in arrays)
    assert [door_of(a)[0].scale.x for a in arrays] == [0.5 * DOOR_SIZE[0]] * 3
    assert period_ns == 100_000_000
