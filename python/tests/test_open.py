"""spmhd.open on recordings the engine makes here: a finished run, a run killed
with SIGKILL, a damaged file and files that are not recordings."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest

import spmhd
from engine_runs import ENGINE, engine_or_skip

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def engine_args(out_dir, t_end, outputs):
    return [
        ENGINE,
        "--problem",
        "mhd_alfven",
        "--quiet",
        "--threads",
        "1",
        "--set",
        "Mode.NParticles=12",
        "--set",
        f"Time.TEnd={t_end}",
        "--set",
        f"IO.OutputFileNumber={outputs}",
        "--set",
        f"IO.OutDir={out_dir}",
    ]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    engine_or_skip()
    out = tmp_path_factory.mktemp("finished")
    subprocess.run(engine_args(out, 0.1, 4), check=True)
    return out


def energy_dat(path):
    header = [line for line in path.read_text().splitlines() if line.startswith("# [1]")][0]
    names = [c.split("]", 1)[1] for c in header[2:].split()]
    return names, np.loadtxt(path)


def test_a_finished_run_lists_its_frames_and_reads_every_field(finished):
    run = spmhd.open(finished / "mhd_alfven.mcap")
    assert run.complete
    assert run.problem == "mhd_alfven"
    assert [f.index for f in run.frames] == [0, 1, 2, 3, 4]
    assert np.allclose([f.time for f in run.frames], [0, 0.025, 0.05, 0.075, 0.1], rtol=0, atol=1e-12)
    last = run.snapshot(-1)
    assert last.time == run.frames[-1].time and last.n == 12 * 24
    for name in ["id", "mass", "pos", "vel", "u", "B", "psi", "h", "rho", "P"]:
        assert name in last.fields
    assert last["pos"].shape == (last.n, 3)
    assert sorted(last["id"]) == list(range(last.n))
    assert last.describe("B")[0] == "magnetic field"
    # The frames read one by one are the frames of one pass.
    for i, s in enumerate(run.snapshots()):
        assert np.array_equal(s["rho"], run.snapshot(i)["rho"])
    # Mass is conserved exactly; the density sums to it over the box (a 2-D run).
    first = run.snapshot(0)
    assert last["mass"].sum() == first["mass"].sum()


def test_the_energy_table_is_energy_dat(finished):
    run = spmhd.open(finished / "mhd_alfven.mcap")
    table = run.energy()
    names, rows = energy_dat(finished / "Energy.dat")
    assert len(table) == len(rows)
    for k, name in enumerate(names):
        if name in table.dtype.names:
            # Energy.dat prints 13 significant digits.
            assert np.allclose(table[name], rows[:, k], rtol=1e-11, atol=1e-300), name
    assert list(table["step"]) == list(range(len(rows)))
    summary = json.loads((finished / "summary.json").read_text())
    assert table["step"][-1] == summary["steps"]


def test_the_parameters_are_the_effective_ones(finished):
    run = spmhd.open(finished / "mhd_alfven.mcap")
    with open(finished / "effective_param.toml", "rb") as f:
        effective = tomllib.load(f)
    assert run.params == effective
    assert run.params["Time"]["TEnd"] == 0.1
    # The Alfvén wave declares no physical scale.
    assert run.info["units"]["system"] == "dimensionless"
    assert run.units["system"] == "code units (dimensionless)"


def test_a_killed_run_is_read_up_to_its_last_whole_snapshot(tmp_path):
    engine_or_skip()
    child = subprocess.Popen(engine_args(tmp_path, 100, 5000), stderr=subprocess.DEVNULL)
    rec = tmp_path / "mhd_alfven.mcap"
    t0 = time.time()
    try:
        while True:
            assert time.time() - t0 < 120, "no 4 snapshots after 2 minutes"
            try:
                if len(spmhd.open(rec).frames) >= 4:
                    break
            except (FileNotFoundError, spmhd.CorruptRecording):
                pass
            time.sleep(0.1)
    finally:
        child.kill()
        child.wait()
    run = spmhd.open(rec)
    assert not run.complete
    assert len(run.frames) >= 4
    replay = json.loads(
        subprocess.run([ENGINE, "replay", str(rec), "--json"], check=True, capture_output=True).stdout
    )
    assert len(run.frames) == len(replay["frames"]), "the engine's own reader sees as many"
    last = run.snapshot(-1)
    assert last.n == 12 * 24 and np.all(np.isfinite(last["rho"]))


def test_a_damaged_chunk_is_named_not_read_as_data(finished, tmp_path):
    data = bytearray((finished / "mhd_alfven.mcap").read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad = tmp_path / "damaged.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(spmhd.CorruptRecording, match="damaged"):
        spmhd.open(bad)


def test_files_that_are_not_recordings_say_so(tmp_path):
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording\n" * 10)
    with pytest.raises(spmhd.CorruptRecording, match="not an MCAP recording"):
        spmhd.open(text)
    with pytest.raises(FileNotFoundError, match="no such recording"):
        spmhd.open(tmp_path / "missing.mcap")


def test_a_frame_out_of_range_names_the_range(finished):
    run = spmhd.open(finished / "mhd_alfven.mcap")
    with pytest.raises(IndexError, match=r"frames 0\.\.4"):
        run.snapshot(5)
    with pytest.raises(KeyError, match="no field 'temperature'"):
        run.snapshot(0)["temperature"]
