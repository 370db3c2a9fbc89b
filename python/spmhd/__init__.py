"""Reading the engine's MCAP recordings: `spmhd.open("runs/mhd_ot/mhd_ot.mcap")`."""

from .recording import CorruptRecording
from .run import Frame, Run, open
from .snapshot import FIELD_INFO, Snapshot

__all__ = ["open", "Run", "Frame", "Snapshot", "CorruptRecording", "FIELD_INFO"]
__version__ = "0.1.0"
