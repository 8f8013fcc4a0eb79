"""``lift-kinematics reindex BAG``: rebuild a bag's metadata.yaml from its storage file.

Like ``ros2 bag reindex``, for a bag whose recorder did not close it (killed with SIGKILL,
a crash, power loss). The recorder commits what it received at least every second
(:mod:`lift_kinematics.bags.record`), so the storage file holds the recording up to that point:

- sqlite3: opening the database rolls back the transaction that was open at the kill; a
  bag is cut if its ``metadata`` table is empty (rosbag2 and rosbags fill it on close);
- mcap: a file without the closing records (DataEnd, footer) is cut; it is finished in
  place after its last complete record (an unreadable, partly written record is dropped),
  without a summary section, which readers replace by a scan of the file.

The rebuilt metadata.yaml (rosbag2 version 9) names the topics, their types, type hashes
and offered QoS, and counts the messages; a cut recording is marked in its ``custom_data``
(:data:`CUT_KEY`), so that check-bag says it was cut.
"""

import io
import pathlib
import sqlite3
import struct

from lift_kinematics.bags.typestore import BagError, CUT_KEY
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import dump_qos_v9
from ruamel.yaml import YAML

_MCAP_MAGIC = b'\x89MCAP0\r\n'
_MCAP_DATA_END = b'\x0f' + struct.pack('<QI', 4, 0)  # DataEnd, no CRC
_MCAP_FOOTER = b'\x02' + struct.pack('<QQQI', 20, 0, 0, 0)  # no summary section
_STORAGES = {'.mcap': 'mcap', '.db3': 'sqlite3'}


def _finish_sqlite3(path):
    """Open the database (rolling back an open transaction); return True if it was cut."""
    try:
        connection = sqlite3.connect(path)
        try:
            tables = {name for (name,) in connection.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            if 'metadata' not in tables:
                return False  # an older rosbag2 schema: it cannot tell
            (rows,) = connection.execute('SELECT count(*) FROM metadata').fetchone()
            return rows == 0
        finally:
            connection.close()
    except sqlite3.Error as error:
        raise BagError(f'cannot open {path}: {error}') from None


def _finish_mcap(path):
    """Finish an mcap file that lacks its closing records; return True if it was cut."""
    with path.open('r+b') as f:
        if f.read(8) != _MCAP_MAGIC:
            raise BagError(f'{path} is not an mcap file (no magic at its start)')
        size = f.seek(0, io.SEEK_END)
        f.seek(size - 8)
        if size >= 16 + len(_MCAP_FOOTER) and f.read(8) == _MCAP_MAGIC:
            return False
        end = 8  # the end of the last complete record
        while True:
            f.seek(end)
            head = f.read(9)
            if len(head) < 9:
                break
            opcode, length = head[0], struct.unpack('<Q', head[1:])[0]
            if opcode in (0x0F, 0x02) or end + 9 + length > size:
                break  # the data ends here, or the record was cut
            end += 9 + length
        f.truncate(end)
        f.seek(end)
        f.write(_MCAP_DATA_END + _MCAP_FOOTER + _MCAP_MAGIC)
    return True


def _metadata(storage_file, storage, cut):
    """Return the rosbag2 (version 9) metadata dict of ``storage_file``, read with rosbags."""
    try:
        with Reader(storage_file) as reader:
            count = reader.message_count
            start = reader.start_time if count else 0
            duration = reader.end_time - 1 - start if count else 0
            topics = [{
                'topic_metadata': {
                    'name': c.topic,
                    'type': c.msgtype,
                    'serialization_format': c.ext.serialization_format,
                    'offered_qos_profiles': dump_qos_v9(c.ext.offered_qos_profiles),
                    'type_description_hash': c.digest,
                },
                'message_count': c.msgcount,
            } for c in reader.connections]
    except Exception as error:  # noqa: B902 - rosbags raises many kinds on corrupt files
        raise BagError(f'cannot read {storage_file}: {type(error).__name__}: {error}') from None
    custom = {CUT_KEY: 'the recorder did not close this bag; lift-kinematics reindex rebuilt '
                       'its metadata from the storage file'} if cut else None
    return {'rosbag2_bagfile_information': {
        'version': 9,
        'storage_identifier': storage,
        'relative_file_paths': [storage_file.name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': topics,
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': storage_file.name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': custom,
        'ros_distro': 'rosbags',
    }}


def reindex(path):
    """Finish the storage file of bag directory ``path`` and rewrite its metadata.yaml.

    :return: (cut, message count, duration in s): cut is True if the recorder did not close
        the bag
    :raises BagError: if ``path`` is not a bag directory with one readable storage file
    """
    path = pathlib.Path(path)
    if not path.is_dir():
        raise BagError(f'{path} is not a bag directory')
    files = sorted(f for f in path.iterdir() if f.suffix in _STORAGES)
    if len(files) != 1:
        raise BagError(f'{path} holds {len(files)} storage files (.mcap or .db3); '
                       'reindex needs exactly one')
    storage_file = files[0]
    storage = _STORAGES[storage_file.suffix]
    cut = (_finish_mcap if storage == 'mcap' else _finish_sqlite3)(storage_file)
    metadata = _metadata(storage_file, storage, cut)
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    text = io.StringIO()
    yaml.dump(metadata, text)
    temporary = path / 'metadata.yaml.tmp'
    temporary.write_text(text.getvalue(), encoding='utf-8')
    temporary.replace(path / 'metadata.yaml')
    info = metadata['rosbag2_bagfile_information']
    return cut, info['message_count'], info['duration']['nanoseconds'] * 1e-9
