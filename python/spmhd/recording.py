"""One pass over an MCAP recording of the engine: its records in file order,
with chunk CRCs checked, ending quietly where a killed run's file stops.

Topics (see the engine's `recording/writer.rs`): `/run/info` (JSON, once),
`/snapshot` (`spmhd.snapshot.v1`), `/diagnostics` (JSON, every step) and
`/particles` (a Foxglove point cloud, ignored here).
"""

import struct

from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.records import Channel, Footer, Message
from mcap.stream_reader import CRCValidationError, StreamReader

try:  # the compression the engine writes; a damaged chunk fails to decompress
    from zstandard import ZstdError
except ImportError:  # pragma: no cover (mcap depends on zstandard)

    class ZstdError(Exception):
        pass


TOPIC_RUN_INFO = "/run/info"
TOPIC_SNAPSHOT = "/snapshot"
TOPIC_DIAGNOSTICS = "/diagnostics"


class CorruptRecording(Exception):
    """A recording whose bytes are damaged (a chunk's CRC does not match), or
    that is not one of the engine's recordings."""


class Messages:
    """Iterates over (topic, message) for the messages of `topics`, in file
    order. Once exhausted, `complete` says whether the file ended with the
    MCAP footer (a finished run) or stopped short (a killed run, whose whole
    chunks before the cut are all read)."""

    def __init__(self, path, topics):
        self.path = path
        self.topics = set(topics)
        self.complete = None

    def __iter__(self):
        self.complete = yield from self._read()

    def _read(self):
        seen = 0
        with open(self.path, "rb") as f:
            reader = StreamReader(f, validate_crcs=True)
            channels = {}
            try:
                for record in reader.records:
                    if isinstance(record, Channel):
                        channels[record.id] = record.topic
                    elif isinstance(record, Message):
                        seen += 1
                        topic = channels.get(record.channel_id)
                        if topic in self.topics:
                            yield topic, record
                    elif isinstance(record, Footer):
                        return True
            except (CRCValidationError, ZstdError) as e:
                raise CorruptRecording(f"{self.path}: the chunk after message {seen} is damaged ({e})") from e
            except (EndOfFile, RecordLengthLimitExceeded, struct.error, EOFError):
                return False
            except (McapError, ValueError) as e:
                if seen == 0:
                    raise CorruptRecording(f"{self.path}: not an MCAP recording of the engine ({e})") from e
                # A cut inside a chunk's compressed body: the chunks before it stand.
                return False
        return False
