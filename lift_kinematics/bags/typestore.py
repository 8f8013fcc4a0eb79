"""Message types of the node's topics for rosbags: typestore, embedded definitions, hashes.

Shared by the recorder (which embeds each type's definition and RIHS01 hash in the bag, as
``ros2 bag record`` does) and the bag reader (which decodes with the embedded definitions,
or with the installed .msg files when a bag has none).
"""

from lift_kinematics.ros.share import share_directory
from lift_kinematics.ros.topics import CUSTOM_TYPES, INTERFACE_PACKAGE, JOURNEY_TYPE
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.typesys import get_types_from_idl, get_types_from_msg, get_typestore, Stores

_SEPARATOR = '=' * 80 + '\n'
# The custom_data key of metadata.yaml that marks a recording its recorder did not close
# (written by lift-kinematics reindex, read by check-bag); its value says what happened.
CUT_KEY = 'lift_kinematics.cut'
# Fields of the Journey type since ~/journey announces every motion with its start state; a
# bag whose Journey lacks them was recorded by an older node and cannot be rebuilt.
JOURNEY_START_FIELDS = ('kind', 'start_velocity', 'start_acceleration', 'target_position')


class BagError(Exception):
    """A bag or type definition that cannot be read; the message says what and why."""


def installed_typestore():
    """Return a rosbags typestore of ROS 2 Jazzy plus our installed .msg definitions.

    :raises BagError: if lift_kinematics_interfaces is not installed
    """
    share = share_directory(INTERFACE_PACKAGE)
    if share is None:
        raise BagError(f'{INTERFACE_PACKAGE} is not installed (no share/{INTERFACE_PACKAGE} '
                       'under AMENT_PREFIX_PATH or this interpreter\'s prefix)')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for msgtype in CUSTOM_TYPES:
        path = share / 'msg' / (msgtype.rsplit('/', 1)[1] + '.msg')
        try:
            types.update(get_types_from_msg(path.read_text(encoding='utf-8'), msgtype))
        except OSError as error:
            raise BagError(f'cannot read the definition of {msgtype}: {error}') from None
    typestore.register(types)
    return typestore


def message_definition(typestore, msgtype):
    """Return (definition text, RIHS01 hash) of ``msgtype`` in rosbag2's ``ros2msg`` form.

    The text is the type's fields followed by each nested type after a line of 80 '=' and
    ``MSG: pkg/Type``, which is what ``ros2 bag record`` (Jazzy) embeds and other tools parse.
    """
    text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    return text, typestore.hash_rihs01(msgtype)


def types_from_definition(msgdef, msgtype):
    """Parse one embedded message definition (ros2msg or ros2idl) into a rosbags types dict."""
    if msgdef.format == MessageDefinitionFormat.MSG:
        return get_types_from_msg(msgdef.data, msgtype)
    types = {}
    if msgdef.data.startswith(_SEPARATOR + 'IDL: '):
        for section in msgdef.data.split(_SEPARATOR)[1:]:
            types.update(get_types_from_idl(section.split('\n', 1)[1]))
    else:
        types.update(get_types_from_idl(msgdef.data))
    return types


def check_journey_type(typestore, topic):
    """Raise BagError if ``topic``'s Journey type in ``typestore`` is the old one (no start state).

    :param topic: the ~/journey topic's name, for the message
    """
    fields = {name for name, _ in typestore.fielddefs[JOURNEY_TYPE][1]}
    if not fields.issuperset(JOURNEY_START_FIELDS):
        raise BagError(f"this bag's {topic} is the old {JOURNEY_TYPE} (no start state): "
                       're-record it with this version')
