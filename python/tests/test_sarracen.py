"""run.to_sarracen: sarracen renders our particles with our kernel, and its
map of the Orszag–Tang density is the engine's own gridded export."""

import numpy as np
import pytest

from engine_runs import export, record

pytest.importorskip("sarracen")


@pytest.fixture(scope="module")
def ot(tmp_path_factory):
    out = tmp_path_factory.mktemp("ot")
    run = record(out, "mhd_ot", "Mode.NParticles=64", "Time.TEnd=0.5")
    return run, export(run, out / "rho.npz", 64)


def test_our_kernels_are_normalised_in_every_dimension():
    from spmhd.sarracen_frame import kernel

    for name in ["Gaussian", "cubic spline", "Wendland C2"]:
        k = kernel(name)
        r = np.linspace(0, k.get_radius(), 20001)
        for dim, surface in [(1, 2), (2, 2 * np.pi), (3, 4 * np.pi)]:
            w = np.array([k.w(q, dim) for q in r])
            assert surface * np.trapezoid(w * r ** (dim - 1), r) == pytest.approx(1, rel=1e-6), (name, dim)


def test_sarracen_renders_the_orszag_tang_density_as_our_export(ot):
    run, exported = ot
    sdf = run.to_sarracen(-1)
    assert sdf.params["time"] == 0.5
    assert len(sdf) > run.frames[-1].n, "the periodic box is padded with images"
    lo, hi = sdf.params["box_lo"], sdf.params["box_hi"]
    ours = exported["rho"]
    ny, nx = ours.shape
    theirs = sdf.sph_interpolate("rho", x_pixels=nx, y_pixels=ny, xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]))
    l1 = np.abs(theirs - ours).sum() / np.abs(ours).sum()
    assert l1 <= 0.05, f"sarracen against our export: L1 {l1:.4f}"
    # Without the images the box's edges lose up to half their neighbours
    # (measured: 4.1% against 2.4% with them).
    bare = run.to_sarracen(-1, periodic_images=False).sph_interpolate(
        "rho", x_pixels=nx, y_pixels=ny, xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1])
    )
    assert np.abs(bare - ours).sum() / np.abs(ours).sum() > 1.5 * l1
    ax = sdf.render("rho", xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]))
    assert ax.get_images(), "render draws the map"


def test_a_column_projection_of_a_3d_box_holds_its_mass(tmp_path):
    from sarracen.interpolate import interpolate_3d_proj

    run = record(tmp_path, "mhd_ot", "Problem.Dim=3", "Mode.NParticles=12", "Time.TEnd=0.01")
    lo, hi = np.array(run.info["box_lo"]), np.array(run.info["box_hi"])
    sdf = run.to_sarracen(-1, periodic_images="xz")
    column = interpolate_3d_proj(
        sdf, "rho", x="x", y="z", x_pixels=48, y_pixels=30, xlim=(lo[0], hi[0]), ylim=(lo[2], hi[2])
    )
    # The mean column over the x-z face is the mass per unit area.
    mass = run.snapshot(-1)["mass"].sum()
    assert column.mean() == pytest.approx(mass / ((hi[0] - lo[0]) * (hi[2] - lo[2])), rel=5e-3)
    with pytest.raises(ValueError, match="axes are 'xyz'"):
        run.to_sarracen(-1, periodic_images="xw")
