"""The `spmhd.snapshot.v1` message: a JSON header, then every particle field
as a little-endian array in particle-id order.

Layout (the engine's `recording/snapshot.rs`): u32 H, H bytes of JSON
{"format", "time", "step", "dt", "n", "fields": [{"name", "dtype", "shape",
"offset"}], "restart"}, zero padding to a multiple of 8, then field k at
align8(4 + H) + offset_k.
"""

import json
import struct

import numpy as np

FORMAT = "spmhd.snapshot.v1"

# What the core's fields are, and their dimension in code units (M, L, T:
# the problem's mass, length and time units; B in units where the magnetic
# pressure is B^2/2, as in the seed). In a 2-D run M is a mass per unit
# length along z. A plugin's own columns are not listed.
FIELD_INFO = {
    "id": ("particle id", "1"),
    "mass": ("mass", "M"),
    "pos": ("position", "L"),
    "vel": ("velocity", "L T^-1"),
    "u": ("specific internal energy", "L^2 T^-2"),
    "B": ("magnetic field", "M^1/2 L^-1/2 T^-1"),
    "psi": ("divergence-cleaning potential psi", "M^1/2 L^1/2 T^-2"),
    "h": ("smoothing length (Gaussian exp(-r^2/h^2), or the kernel's own h)", "L"),
    "rho": ("density", "M L^-3"),
    "P": ("gas pressure", "M L^-1 T^-2"),
    "cs": ("sound speed", "L T^-1"),
    "divB": ("div B", "M^1/2 L^-3/2 T^-1"),
    "acc": ("acceleration", "L T^-2"),
    "dudt": ("du/dt", "L^2 T^-3"),
    "dBdt": ("dB/dt", "M^1/2 L^-1/2 T^-2"),
    "dpsidt": ("dpsi/dt", "M^1/2 L^1/2 T^-3"),
    "frozen": ("1 for a boundary particle held fixed, else 0", "1"),
}


class Snapshot:
    """One frame: `time`, `step`, `dt`, `n` and the particle fields, read as
    `s["rho"]` (numpy arrays sharing the message's bytes, read-only)."""

    def __init__(self, header, arrays):
        self.time = header["time"]
        self.step = header["step"]
        self.dt = header["dt"]
        self.n = header["n"]
        self._arrays = arrays

    @property
    def fields(self):
        """The recorded field names, in the recording's order."""
        return list(self._arrays)

    def __getitem__(self, name):
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError(f"no field {name!r} in this snapshot; it has {', '.join(self._arrays)}") from None

    def __contains__(self, name):
        return name in self._arrays

    def describe(self, name):
        """(what the field is, its dimension in code units); a plugin's column
        not known here reads ("plugin column", "?")."""
        self[name]
        return FIELD_INFO.get(name, ("plugin column", "?"))

    def __repr__(self):
        return f"Snapshot(time={self.time}, step={self.step}, n={self.n}, fields={self.fields})"


def header_of(data):
    """The JSON header of a snapshot message."""
    (length,) = struct.unpack_from("<I", data, 0)
    header = json.loads(bytes(data[4 : 4 + length]))
    if header.get("format") != FORMAT:
        raise ValueError(f"snapshot format {header.get('format')!r}, expected {FORMAT!r}")
    return header, (4 + length + 7) // 8 * 8


def decode(data):
    """A `Snapshot` from a message's bytes."""
    header, base = header_of(data)
    arrays = {}
    for f in header["fields"]:
        count = int(np.prod(f["shape"]))
        a = np.frombuffer(data, dtype=f["dtype"], count=count, offset=base + f["offset"])
        arrays[f["name"]] = a.reshape(f["shape"])
    return Snapshot(header, arrays)
