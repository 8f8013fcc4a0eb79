"""A bag as a list of records, read and written with rosbags: what the mutation tests change.

A :class:`Record` is one message of a bag (topic, log time, decoded message, and its CDR
bytes while unchanged); :func:`read_records` reads a bag into records, :func:`write_records`
writes records into a new bag (mcap or sqlite3), each topic with its type's definition and
RIHS01 hash as ``lift-kinematics record`` embeds them. A record whose message was replaced is
serialized again; the others keep their bytes.
"""

import dataclasses
import pathlib
from typing import Optional

from lift_kinematics.bags import typestore as bag_types
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer

STORE = bag_types.installed_typestore()


@dataclasses.dataclass(frozen=True)
class Record:
    """One message of a bag: its topic, type, log time (ns), message and CDR bytes (or None)."""

    topic: str
    msgtype: str
    log_ns: int
    message: object
    raw: Optional[bytes] = None
    # The bag's own definition of its type (text, RIHS01 hash) and the typestore that reads
    # and writes it, for a record read from a bag (an older node's Journey, say); None: the
    # installed type (STORE).
    source: Optional[tuple] = None

    def replaced(self, **changes):
        """Return this record with its message's fields ``changes`` (it is serialized anew)."""
        return dataclasses.replace(self, message=dataclasses.replace(self.message, **changes),
                                   raw=None)

    def at(self, log_ns):
        """Return this record logged at ``log_ns`` instead (its bytes kept)."""
        return dataclasses.replace(self, log_ns=int(log_ns))


def stamp_ns(stamp):
    """Return a builtin_interfaces Time or Duration as integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def time_msg(t_ns, msgtype='builtin_interfaces/msg/Time'):
    """Return a builtin_interfaces Time (or Duration, by ``msgtype``) of ``t_ns`` whole ns."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return STORE.types[msgtype](sec=sec, nanosec=nanosec)


def with_stamp(message, t_ns):
    """Return ``message`` (with a header) stamped ``t_ns`` ns."""
    return dataclasses.replace(message, header=dataclasses.replace(
        message.header, stamp=time_msg(t_ns)))


def read_records(path):
    """Return the records of the bag at ``path`` in log-time order."""
    with AnyReader([pathlib.Path(path)]) as reader:
        return [Record(c.topic, c.msgtype, log_ns, reader.deserialize(raw, c.msgtype), raw,
                       (c.msgdef.data, c.digest, reader.typestore))
                for c, log_ns, raw in reader.messages()]


def write_records(path, records, storage='mcap'):
    """Write ``records`` (sorted by log time here) into a new bag at ``path``; return it.

    Each topic gets one connection, typed by its first record, with the definition and RIHS01
    hash of its type its bag had (:attr:`Record.source`), else the installed ones.
    """
    path = pathlib.Path(path)
    with Writer(path, version=9, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        connections = {}
        for record in sorted(records, key=lambda r: r.log_ns):
            connection = connections.get(record.topic)
            if connection is None:
                msgdef, rihs01 = record.source[:2] if record.source else \
                    bag_types.message_definition(STORE, record.msgtype)
                connection = connections[record.topic] = writer.add_connection(
                    record.topic, record.msgtype, msgdef=msgdef, rihs01=rihs01)
            store = record.source[2] if record.source else STORE
            raw = record.raw if record.raw is not None else store.serialize_cdr(
                record.message, record.msgtype)
            writer.write(connection, record.log_ns, raw)
    return path
