"""SWIFT-layout HDF5 snapshots: read back by h5py, swiftsimio and yt's SWIFT
frontend, with the XDMF sidecar naming datasets that exist."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from engine_runs import export, record
from spmhd import swift

h5py = pytest.importorskip("h5py")


@pytest.fixture(scope="module")
def ot2d(tmp_path_factory):
    out = tmp_path_factory.mktemp("ot2d")
    run = record(out, "mhd_ot", "Mode.NParticles=32", "Time.TEnd=0.02")
    return run, swift.write(run, -1, str(out / "ot_0001.hdf5"))


@pytest.fixture(scope="module")
def ot3d(tmp_path_factory):
    out = tmp_path_factory.mktemp("ot3d")
    run = record(out, "mhd_ot", "Problem.Dim=3", "Mode.NParticles=24", "Time.TEnd=0.01")
    return run, swift.write(run, -1, str(out / "ot3d_0001.hdf5"))


def test_the_file_holds_the_snapshot_in_swift_names(ot2d):
    run, path = ot2d
    s = run.snapshot(-1)
    with h5py.File(path, "r") as f:
        assert f["Header"].attrs["Code"] == b"SWIFT"
        assert f["Header"].attrs["Dimension"][0] == 2
        assert f["Header"].attrs["Time"][0] == s.time
        gas = f["PartType0"]
        assert np.array_equal(gas["Densities"][:], s["rho"])
        assert np.array_equal(gas["MagneticFluxDensities"][:], np.sqrt(4 * np.pi) * s["B"])
        assert np.array_equal(gas["ParticleIDs"][:], s["id"])
        h_s, support = swift.kernel_conversion(run.info["kernel"]["name"], 2)
        assert np.allclose(gas["SmoothingLengths"][:], h_s * s["h"], rtol=1e-15)
        assert f["HydroScheme"].attrs["Kernel gamma"][0] == pytest.approx(support / h_s)
        assert f["HydroScheme"].attrs["Adiabatic index"][0] == run.info["gamma"]


def test_kernel_conversion_is_two_sigma():
    # A Gaussian exp(-r^2/h^2) has sigma = h/sqrt(2) per axis; the cut at 3h
    # trims it by < 0.1%. The M4 spline in 3-D has SWIFT's gamma_K = 1.825742.
    h_s, support = swift.kernel_conversion("Gaussian", 3)
    assert h_s == pytest.approx(np.sqrt(2), rel=2e-3) and support == 3.0
    h_s, support = swift.kernel_conversion("cubic spline", 3)
    assert support / h_s == pytest.approx(1.825742, rel=1e-5)
    h_s, support = swift.kernel_conversion("Wendland C2", 3)
    assert support / h_s == pytest.approx(1.936492, rel=1e-5)
    with pytest.raises(ValueError, match="knows Gaussian"):
        swift.kernel_conversion("top hat", 3)


def test_swiftsimio_loads_it_with_units(ot2d):
    swiftsimio = pytest.importorskip("swiftsimio")
    run, path = ot2d
    s = run.snapshot(-1)
    data = swiftsimio.load(path)
    assert data.metadata.dimension == 2
    assert float(data.metadata.time) == s.time
    assert np.allclose(data.metadata.boxsize[:2].value, np.array(run.info["box_hi"][:2]))
    assert np.array_equal(data.gas.densities.value, s["rho"])
    assert np.array_equal(data.gas.internal_energies.value, s["u"])
    # B^2/(8 pi) is a pressure (Gaussian units): B in M^1/2 L^-1/2 T^-1.
    assert (data.gas.magnetic_flux_densities.units**2 / data.gas.pressures.units).is_dimensionless


def test_yt_and_swiftsimio_load_a_3d_run_with_its_box_and_time(ot3d):
    yt = pytest.importorskip("yt")
    swiftsimio = pytest.importorskip("swiftsimio")
    run, path = ot3d
    s = run.snapshot(-1)
    data = swiftsimio.load(path)
    assert data.metadata.dimension == 3 and float(data.metadata.time) == s.time
    assert np.array_equal(data.gas.velocities.value, s["vel"])
    ds = yt.load(path)
    assert ds.dimensionality == 3
    assert list(ds.periodicity) == [True, True, True]
    assert float(ds.current_time) == s.time
    assert np.allclose(ds.domain_right_edge.value, run.info["box_hi"])
    ad = ds.all_data()
    order = np.argsort(np.asarray(ad["PartType0", "ParticleIDs"]))
    assert np.array_equal(np.asarray(ad["gas", "density"])[order], s["rho"][np.argsort(s["id"])])


def test_the_xdmf_sidecar_names_datasets_that_exist(ot2d):
    run, path = ot2d
    tree = ET.parse(os.path.splitext(path)[0] + ".xmf")
    items = tree.getroot().iter("DataItem")
    with h5py.File(path, "r") as f:
        n = 0
        for item in items:
            file, dataset = item.text.split(":")
            assert file == os.path.basename(path)
            dims = tuple(int(d) for d in item.attrib["Dimensions"].split())
            assert f[dataset].shape == dims, dataset
            n += 1
        assert n == len(f["PartType0"])


def test_a_yt_slice_of_the_3d_orszag_tang_density_is_our_gridded_export(tmp_path):
    # The 3-D Orszag-Tang slab at t = 0.25 (density 0.08-0.44, rms 34% about
    # its mean), 11 664 particles: yt's slice through the mid-plane, from the
    # SWIFT file with its own cubic kernel on SmoothingLengths, against the
    # engine's own mid-plane map (appendix-A interpolation with our kernel).
    yt = pytest.importorskip("yt")
    run = record(tmp_path, "mhd_ot", "Problem.Dim=3", "Mode.NParticles=24", "Time.TEnd=0.25")
    ours = export(run, tmp_path / "rho.npz", 48)
    ds = yt.load(swift.write(run, -1, str(tmp_path / "ot3d.hdf5")))
    ny, nx = ours["rho"].shape
    frb = ds.slice("z", float(ours["z"])).to_frb(
        ds.domain_width[0], (ny, nx), height=ds.domain_width[1], center=ds.domain_center
    )
    theirs = np.asarray(frb["gas", "density"])
    assert ours["rho"].std() > 0.3 * ours["rho"].mean(), "the vortex has structure by now"
    l1 = np.abs(theirs - ours["rho"]).sum() / np.abs(ours["rho"]).sum()
    assert l1 <= 0.02, f"yt slice against our export: L1 {l1:.4f}"


def test_the_command_line_writes_every_frame(ot2d, tmp_path):
    run, _ = ot2d
    out = tmp_path / "swift"
    r = subprocess.run(
        [sys.executable, "-m", "spmhd.swift", run.path, "--frame", "all", "--out", str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    assert sorted(os.listdir(out)) == [
        "mhd_ot_0000.hdf5",
        "mhd_ot_0000.xmf",
        "mhd_ot_0001.hdf5",
        "mhd_ot_0001.xmf",
    ]
    assert "frame 1 (t = 0.02)" in r.stdout
    with h5py.File(out / "mhd_ot_0000.hdf5", "r") as f:
        assert f["Header"].attrs["Time"][0] == 0.0
    bad = subprocess.run(
        [sys.executable, "-m", "spmhd.swift", run.path, "--frame", "7", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "frames 0..1" in bad.stderr


@pytest.fixture(scope="module")
def collapse(tmp_path_factory):
    out = tmp_path_factory.mktemp("collapse")
    os.environ["SPMHD_GLASS_DIR"] = str(tmp_path_factory.mktemp("glass"))
    run = record(out, "mhd_collapse", "Mode.ICFFile=1e3_sphere.bin", "Time.TEnd=0.01")
    return run, swift.write(run, -1, str(out / "collapse_0001.hdf5"))


def test_the_collapse_is_in_physical_units_for_swiftsimio_and_yt(collapse):
    swiftsimio = pytest.importorskip("swiftsimio")
    yt = pytest.importorskip("yt")
    run, path = collapse
    s = run.snapshot(-1)
    cloud = run.info["physical_units"]
    # The declared system names its base units: G = c_s = rho0 = 1.
    assert run.units["names"]["length"].startswith("L_u")
    assert run.units["mass_g"] == pytest.approx(cloud["mass_msun"] * 1.989e33, rel=1e-9)
    data = swiftsimio.load(path)
    rho = data.gas.densities.to("g/cm**3").value
    assert np.allclose(rho, s["rho"] * cloud["density_g_cm3"], rtol=1e-3)
    b_ug = np.linalg.norm(data.gas.magnetic_flux_densities.to("uG").value, axis=1)
    assert np.allclose(b_ug, np.linalg.norm(s["B"], axis=1) * cloud["field_microgauss"], rtol=1e-3)
    r_au = data.gas.coordinates.to("AU").value
    lo = np.array(run.info["box_lo"])
    assert np.allclose(r_au, (s["pos"] - lo) * cloud["length_au"], rtol=1e-3)
    assert float(data.metadata.time.to("yr").value) == pytest.approx(s.time * cloud["time_yr"], rel=1e-3)
    ds = yt.load(path)
    assert list(ds.periodicity) == [False, False, False]
    assert float(ds.length_unit.to("AU")) == pytest.approx(cloud["length_au"], rel=1e-3)
    ad = ds.all_data()
    assert float(ad["gas", "density"].to("g/cm**3").max()) == pytest.approx(rho.max(), rel=1e-6)
