"""A recorded run: its frames, snapshots, per-step energies and parameters."""

import json
import os
from dataclasses import dataclass

import numpy as np

from . import snapshot as snap
from .recording import TOPIC_DIAGNOSTICS, TOPIC_RUN_INFO, TOPIC_SNAPSHOT, CorruptRecording, Messages


@dataclass(frozen=True)
class Frame:
    """One snapshot's place in the recording."""

    index: int
    time: float
    step: int
    n: int


class Run:
    """A recording opened by `spmhd.open`. Reading it once on open lists the
    frames and keeps the run information and the per-step diagnostics; each
    `snapshot(i)` reads the file again up to frame i (snapshots are large)."""

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise FileNotFoundError(f"{self.path}: no such recording")
        self.info = None
        self.frames = []
        self._diagnostics = []
        messages = Messages(self.path, [TOPIC_RUN_INFO, TOPIC_SNAPSHOT, TOPIC_DIAGNOSTICS])
        for topic, m in messages:
            if topic == TOPIC_RUN_INFO:
                self.info = json.loads(m.data)
            elif topic == TOPIC_DIAGNOSTICS:
                self._diagnostics.append(json.loads(m.data))
            else:
                header, _ = snap.header_of(m.data)
                self.frames.append(Frame(len(self.frames), header["time"], header["step"], header["n"]))
        if self.info is None:
            raise CorruptRecording(f"{self.path}: no /run/info message (not a recording of the engine?)")
        self.complete = messages.complete
        self._last = None

    @property
    def problem(self):
        return self.info["problem"]

    @property
    def units(self):
        """One code unit of mass, length and time in cgs: the unit system
        the problem declares (`/run/info`'s `units`; the collapse's cloud
        units), else code units (1 each, named so)."""
        return units_of(self.info)

    @property
    def params(self):
        """The run's effective parameters, by section and key (as `effective_param.toml`)."""
        return self.info["params"]

    def __len__(self):
        return len(self.frames)

    def __repr__(self):
        state = "complete" if self.complete else "cut short"
        return f"Run({self.path!r}: {self.problem}, {len(self.frames)} frames, {state})"

    def _index(self, i):
        n = len(self.frames)
        if not -n <= i < n:
            raise IndexError(f"frame {i}: {self.path} has frames 0..{n - 1}")
        return i % n

    def snapshot(self, i):
        """Frame i (negative counts from the end) as a `Snapshot`."""
        i = self._index(i)
        if self._last is not None and self._last[0] == i:
            return self._last[1]
        for k, (_, m) in enumerate(Messages(self.path, [TOPIC_SNAPSHOT])):
            if k == i:
                s = snap.decode(m.data)
                self._last = (i, s)
                return s
        raise CorruptRecording(f"{self.path}: frame {i} was listed but cannot be read again")

    def snapshots(self):
        """Every frame in order, in one pass over the file."""
        for _, m in Messages(self.path, [TOPIC_SNAPSHOT]):
            yield snap.decode(m.data)

    def energy(self):
        """The per-step diagnostics (t, the energies, ∇·B measures, dt, step,
        and E_grav where gravity acts), one row per step, as a numpy
        structured array: `run.energy()["E_tot"]`."""
        rows = self._diagnostics
        names = []
        for r in rows:
            names.extend(k for k in r if k not in names)
        order = ["t"] + [k for k in names if k != "t"]
        dtype = [(k, np.uint64 if k == "step" else np.float64) for k in order]
        table = np.zeros(len(rows), dtype=dtype)
        for k in order:
            missing = 0 if k == "step" else np.nan
            table[k] = [r.get(k, missing) for r in rows]
        return table

    def to_swift_hdf5(self, i, path):
        """Frame i as a SWIFT-layout HDF5 snapshot at `path` (and its .xmf);
        see `spmhd.swift` (needs h5py)."""
        from . import swift

        return swift.write(self, i, path)

    def to_sarracen(self, i, periodic_images=True):
        """Frame i as a sarracen SarracenDataFrame with the run's kernel (a
        periodic box padded with particle images: True, False or the axes,
        e.g. "xz" for a projection along y); `sdf.render("rho")` renders it.
        See `spmhd.sarracen_frame` (needs sarracen)."""
        from . import sarracen_frame

        return sarracen_frame.frame(self, i, periodic_images)

    def energy_frame(self):
        """`energy()` as a pandas DataFrame (needs pandas)."""
        import pandas

        return pandas.DataFrame(self.energy())


# cgs values of the names the collapse's `physical_units` use (the engine's
# problems/src/collapse_units.rs), for recordings made before `units`.
M_SUN_G = 1.989e33
AU_CM = 1.496e13
YEAR_S = 3.156e7


def units_of(info):
    """`Run.units` from a `/run/info` document: the problem's declared unit
    system (`units`), else the collapse's older `physical_units`, else code
    units."""
    u = info.get("units")
    if u and u.get("system") == "cgs":
        return {
            "mass_g": u["mass"]["cgs"],
            "length_cm": u["length"]["cgs"],
            "time_s": u["time"]["cgs"],
            "system": "cgs (the problem's physical units)",
            "names": {k: u[k]["name"] for k in ("length", "mass", "time")},
        }
    p = info.get("physical_units")
    if p:
        return {
            "mass_g": p["mass_msun"] * M_SUN_G,
            "length_cm": p["length_au"] * AU_CM,
            "time_s": p["time_yr"] * YEAR_S,
            "system": "cgs (the problem's physical units)",
        }
    return {"mass_g": 1.0, "length_cm": 1.0, "time_s": 1.0, "system": "code units (dimensionless)"}


def open(path):  # noqa: A001 (the package's entry point reads as spmhd.open)
    """Opens an engine recording (`runs/PROBLEM/RunName.mcap`), finished or
    cut short by a killed run."""
    return Run(path)
