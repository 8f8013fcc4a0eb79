"""check-bag's comparison of a bag's metadata with what its storage files hold.

A rosbag2 directory's ``metadata.yaml`` says which topics the bag has (name and type), how
many messages each and all of them are, when the first was logged and how long the
recording lasts, and the same for each storage file. rosbags takes all of that from the
metadata, so a file truncated or swapped, or metadata edited or copied from another
recording, would go unseen. :func:`disagreements` compares each of them with the storage,
as read (every message of every topic counted, log times in ns), and says what disagrees.
A bare storage file (an ``.mcap`` or ``.db3`` without its directory) has no metadata but
its own summary: only the topics' counts are compared there.
"""

import collections


class Tally:
    """What the storage holds, counted while it is read: messages per connection, log times."""

    def __init__(self):
        """Start with nothing counted."""
        self.counts = collections.Counter()  # connection id -> messages read
        self.first_ns = None
        self.last_ns = None

    def add(self, connection, log_ns):
        """Count one message of ``connection`` (a rosbags Connection) logged at ``log_ns``."""
        self.counts[connection.id] += 1
        self.first_ns = log_ns if self.first_ns is None else min(self.first_ns, log_ns)
        self.last_ns = log_ns if self.last_ns is None else max(self.last_ns, log_ns)

    @property
    def total(self):
        """The messages read, of every topic."""
        return sum(self.counts.values())


def _differ(what, declared, held):
    return f'{what}: {declared} in the metadata, {held} in the storage'


def _files(storage, tally):
    """Return what the metadata's files list says that the storage does not."""
    files = getattr(storage, 'files', None) or []
    problems = []
    names = sorted(info.get('path', '') for info in files)
    held = sorted(s.path.name for s in getattr(storage, 'storages', []))
    if files and names != held:
        problems.append(_differ('files', names, held))
    if len(files) == 1:  # one file: its figures are the bag's
        info = files[0]
        problems += _times(f'files[0] ({info.get("path")})', info, tally)
        if info.get('message_count') != tally.total:
            problems.append(_differ(f'files[0] ({info.get("path")}) message_count',
                                    info.get('message_count'), tally.total))
    elif files and sum(info.get('message_count', 0) for info in files) != tally.total:
        problems.append(_differ('the files\' message_count', sum(
            info.get('message_count', 0) for info in files), tally.total))
    return problems


def _times(what, info, tally):
    """Return the disagreements of ``info``'s starting_time and duration with ``tally``."""
    start = (info.get('starting_time') or {}).get('nanoseconds_since_epoch')
    duration = (info.get('duration') or {}).get('nanoseconds')
    if tally.first_ns is None:
        return []
    problems = []
    if start != tally.first_ns:
        problems.append(_differ(f'{what} starting_time', f'{start} ns',
                                f'{tally.first_ns} ns (the first log time)'))
    if duration != tally.last_ns - tally.first_ns:
        problems.append(_differ(
            f'{what} duration', f'{duration} ns',
            f'{tally.last_ns - tally.first_ns} ns (the last log time - the first)'))
    return problems


def disagreements(reader, tally):
    """Return what ``reader``'s bag metadata says that its storage does not hold (sentences).

    :param reader: an open rosbags Reader
    :param tally: the :class:`Tally` of every message read from it
    """
    problems = []
    for connection in reader.connections:
        held = tally.counts[connection.id]
        if connection.msgcount != held:
            problems.append(f'{connection.topic} declares {connection.msgcount} messages, the '
                            f'storage holds {held}')
    storage = reader.storage
    if not hasattr(storage, 'files'):
        return problems  # a bare storage file: its connections are its own summary's
    declared = {(c.topic, c.msgtype) for c in reader.connections}
    stored = {(c.topic, c.msgtype) for s in storage.storages for c in s.connections}
    for topic, msgtype in sorted(stored - declared):
        problems.append(f'{topic} [{msgtype}] is in the storage, not in the metadata')
    if reader.message_count != tally.total:
        problems.append(_differ('message_count', reader.message_count, tally.total))
    metadata = storage.metadata
    start = metadata.start_time if metadata.message_count else None
    duration = metadata.duration - 1 if metadata.message_count else None
    problems += _times('the bag', {'starting_time': {'nanoseconds_since_epoch': start},
                                   'duration': {'nanoseconds': duration}}, tally)
    return problems + _files(storage, tally)
