"""A stand-in node for StandardOutputs (lift_kinematics.ros.outputs), in process.

Its publishers record what they are given (``published``: {topic: [messages]}).
"""

from types import SimpleNamespace

from lift_kinematics.ros.outputs import NS_PER_S
from lift_kinematics_interfaces.msg import LiftReference


class StandInNode:
    """What StandardOutputs uses of a node: publishers that record, parameters, a callback."""

    def __init__(self):
        self.published = {}

    def create_publisher(self, msg_type, topic, qos, **kwargs):
        sent = self.published.setdefault(topic, [])
        return SimpleNamespace(publish=sent.append)

    def get_parameter(self, name):
        return SimpleNamespace(value={'joint_name': 'car_joint', 'floor_heights': [0.0, 4.5]}
                               .get(name, True))

    def add_post_set_parameters_callback(self, callback):
        pass


class NoLock:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def reference(position, stamp_ns):
    message = LiftReference(position=position)
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, NS_PER_S)
    message.header.frame_id = 'lift_shaft'
    return message
