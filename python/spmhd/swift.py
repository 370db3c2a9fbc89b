"""Snapshots in SWIFT's HDF5 layout (one file per frame, gas as PartType0),
so that swiftsimio (`swiftsimio.load`) and yt's SWIFT frontend (`yt.load`)
read them, with an XDMF sidecar for ParaView and VisIt.

Smoothing lengths: SWIFT's `SmoothingLengths` are h_S = 2σ, σ being the
kernel's per-axis standard deviation (Dehnen & Aly 2012, SWIFT's kernel
documentation), with the kernel reaching H = γ_K h_S. Ours are converted to
that convention and the factor is written: the Gaussian exp(-r²/h²) has
σ = h/√2 (h_S = 1.4134 h in 2-D once cut at 3h, γ_K = H/h_S = 2.12), the
M4 cubic spline of support 2h has h_S = 1.0954 h in 3-D (γ_K = 1.8257, as
SWIFT's). `HydroScheme` names the kernel, the conversion and `Kernel gamma`.

Units: the `Units` group holds one code unit of mass, length and time in
cgs (`Run.units`: the collapse's cloud units; 1 g, 1 cm, 1 s for the
dimensionless problems, so unyt reports their code values). The field is
written in Gaussian units, B_G = √(4π) B (the code's B has the √(4π)
divided out: B²/2 is its magnetic pressure), so that with those base units
swiftsimio and yt give it in gauss; ψ and ∇·B carry the same factor.

This needs h5py (`pip install "./python[swift]"`).
"""

import numpy as np

# numpy < 2 names it trapz.
trapezoid = getattr(np, "trapezoid", None) or np.trapz


# Per-dataset: (SWIFT name, our field, description, exponents of (M, L, T)).
# The fields scaled by √(4π) to Gaussian units.
GAUSSIAN = {"B", "psi", "divB"}
DATASETS = [
    ("Coordinates", "pos", "Co-moving positions of the particles", (0, 1, 0)),
    ("Velocities", "vel", "Peculiar velocities of the particles", (0, 1, -1)),
    ("Masses", "mass", "Masses of the particles", (1, 0, 0)),
    ("ParticleIDs", "id", "Unique IDs of the particles", (0, 0, 0)),
    (
        "SmoothingLengths",
        "h",
        "Co-moving smoothing lengths (FWHM-like h = 2 sigma, SWIFT convention)",
        (0, 1, 0),
    ),
    ("InternalEnergies", "u", "Co-moving thermal energies per unit mass of the particles", (0, 2, -2)),
    ("Densities", "rho", "Co-moving mass densities of the particles", (1, -3, 0)),
    ("Pressures", "P", "Co-moving pressures of the particles", (1, -1, -2)),
    (
        "MagneticFluxDensities",
        "B",
        "Magnetic flux densities in Gaussian units (B^2/(8 pi) is the magnetic pressure)",
        (0.5, -0.5, -1),
    ),
    (
        "DednerScalars",
        "psi",
        "Divergence-cleaning potential psi (Iwasaki & Inutsuka 2011), Gaussian units",
        (0.5, 0.5, -2),
    ),
    ("MagneticDivergences", "divB", "div B of the particles, Gaussian units", (0.5, -1.5, -1)),
    ("SoundSpeeds", "cs", "Sound speeds of the particles", (0, 1, -1)),
]


# Our kernels' shapes f(q), q = r/h, and supports (the engine's kernels/).
KERNELS = {
    "Gaussian": (lambda q: np.exp(-(q**2)), 3.0),
    "cubic spline": (
        lambda q: np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, 0.25 * np.clip(2 - q, 0, None) ** 3),
        2.0,
    ),
    "Wendland C2": (lambda q: np.clip(1 - 0.5 * q, 0, None) ** 4 * (1 + 2 * q), 2.0),
}


def kernel_conversion(kernel_name, dim):
    """(h_S / h_ours, support H / h_ours) for one of our kernels in `dim`
    dimensions, h_S = 2σ with σ² = ∫ x² W d^d r / ∫ W d^d r along one axis
    (computed numerically, so it holds for each kernel, cut and dimension)."""
    if kernel_name not in KERNELS:
        raise ValueError(f"kernel {kernel_name!r}: the SWIFT export knows {', '.join(KERNELS)}")
    shape, support = KERNELS[kernel_name]
    r = np.linspace(0.0, support, 300001)
    w = shape(r)
    shell = r ** (dim - 1)
    sigma2 = trapezoid(r**2 * w * shell, r) / trapezoid(w * shell, r) / dim
    return 2.0 * np.sqrt(sigma2), support


def _dataset_attrs(description, exps, conversion):
    m, l_, t = exps
    return {
        "Description": description,
        "U_M exponent": np.array([float(m)]),
        "U_L exponent": np.array([float(l_)]),
        "U_t exponent": np.array([float(t)]),
        "U_I exponent": np.array([0.0]),
        "U_T exponent": np.array([0.0]),
        "a-scale exponent": np.array([0.0]),
        "h-scale exponent": np.array([0.0]),
        "Conversion factor to CGS (not including cosmological corrections)": np.array([conversion]),
        "Conversion factor to physical CGS (including cosmological corrections)": np.array([conversion]),
        "Expression for physical CGS units": f"[ g^{m} cm^{l_} s^{t} ]",
        "Lossy compression filter": "None",
        "Value stored as physical": np.array([1], dtype=np.int32),
        "Property can be converted to comoving": np.array([0], dtype=np.int32),
    }


def _text(v):
    """SWIFT writes fixed-length strings, which yt's frontend decodes."""
    return np.bytes_(v) if isinstance(v, str) else v


def _set_attrs(group, attrs):
    for k, v in attrs.items():
        group.attrs[k] = _text(v)


def _header(s, run, box):
    n = s.n
    return {
        "Code": "SWIFT",
        "RunName": run.params["IO"]["RunName"],
        "Dimension": np.array([int(run.info["dim"])], dtype=np.int32),
        "BoxSize": box,
        "Time": np.array([s.time]),
        "Redshift": np.array([0.0]),
        "Scale-factor": np.array([1.0]),
        "NumPart_ThisFile": np.array([n, 0, 0, 0, 0, 0, 0], dtype=np.uint64),
        "NumPart_Total": np.array([n, 0, 0, 0, 0, 0, 0], dtype=np.uint64),
        "NumPart_Total_HighWord": np.zeros(7, dtype=np.uint32),
        "MassTable": np.zeros(7),
        "NumFilesPerSnapshot": np.array([1], dtype=np.int32),
        "ThisFile": np.array([0], dtype=np.int32),
        "Flag_Entropy_ICs": np.array([0], dtype=np.int32),
        "OutputType": "FullVolume",
        "Step": np.array([s.step], dtype=np.int64),
    }


def _units(u):
    """The `Units` group: one code unit in cgs (current and temperature: 1)."""
    return {
        "Unit mass in cgs (U_M)": np.array([u["mass_g"]]),
        "Unit length in cgs (U_L)": np.array([u["length_cm"]]),
        "Unit time in cgs (U_t)": np.array([u["time_s"]]),
        "Unit current in cgs (U_I)": np.array([1.0]),
        "Unit temperature in cgs (U_T)": np.array([1.0]),
    }


def _hydro_scheme(run, h_factor, support):
    info = run.info
    attrs = {
        "Scheme": "Godunov SPMHD (Iwasaki & Inutsuka 2011)",
        "Kernel function": info["kernel"]["name"],
        "Kernel gamma": np.array([support / h_factor]),
        "Smoothing length convention": (
            f"SmoothingLengths = 2 sigma = {h_factor:.6f} h of the engine; "
            f"the kernel reaches {support / h_factor:.6f} SmoothingLengths"
        ),
        "Equation of state": info.get("eos", "ideal"),
        "Dimension": np.array([int(info["dim"])], dtype=np.int32),
        "Kernel eta": np.array([float(run.params["Hydro"]["KernelEta"])]),
        "CFL parameter": np.array([float(run.params["Hydro"]["CFL"])]),
    }
    if "gamma" in info:  # an ideal gas (the barotropic EOS has none)
        attrs["Adiabatic index"] = np.array([float(info["gamma"])])
    return attrs


def _particles(gas, s, lo, h_factor, u):
    """PartType0: our fields under SWIFT's names, converted where the
    conventions differ, each with its unit exponents and CGS factor."""
    for name, field, description, exps in DATASETS:
        if field not in s:
            continue
        data = np.asarray(s[field])
        if field == "pos":
            data = data - lo
        elif field == "h":
            data = data * h_factor
        elif field == "id":
            data = data.astype(np.uint64)
        elif field in GAUSSIAN:
            data = data * np.sqrt(4.0 * np.pi)
        m, l_, t = exps
        to_cgs = u["mass_g"] ** m * u["length_cm"] ** l_ * u["time_s"] ** t
        _set_attrs(gas.create_dataset(name, data=data), _dataset_attrs(description, exps, to_cgs))


def write(run, frame, path):
    """Writes frame `frame` of `run` (an `spmhd.Run`) as a SWIFT-layout HDF5
    file at `path`, and `path` with `.xmf` for the XDMF sidecar. Returns the
    HDF5 path."""
    import h5py

    s = run.snapshot(frame)
    info = run.info
    dim = int(info["dim"])
    lo = np.array(info["box_lo"], dtype=float)
    # A 2-D run's z extent is nil; SWIFT's 2-D boxes carry a z size too.
    box = np.array(info["box_hi"], dtype=float) - lo
    box = np.where(box > 0, box, 1.0)
    # SWIFT is periodic in every direction or in none.
    periodic = int(all(info["periodic"][:dim]))
    h_factor, support = kernel_conversion(info["kernel"]["name"], dim)
    with h5py.File(path, "w") as f:
        _set_attrs(f.create_group("Header"), _header(s, run, box))
        for group in ("Units", "InternalCodeUnits"):
            _set_attrs(f.create_group(group), _units(run.units))
        _set_attrs(
            f.create_group("Policy"),
            {
                k: np.array([int(k in ("hydro", "mhd"))], dtype=np.int32)
                for k in ("cosmological integration", "self gravity", "hydro", "mhd")
            },
        )
        _set_attrs(
            f.create_group("RuntimePars"), {"PeriodicBoundariesOn": np.array([periodic], dtype=np.int32)}
        )
        params = {"InitialConditions:periodic": str(periodic)}
        params.update({f"{sec}:{k}": str(v) for sec, keys in run.params.items() for k, v in keys.items()})
        _set_attrs(f.create_group("Parameters"), params)
        _set_attrs(f.create_group("HydroScheme"), _hydro_scheme(run, h_factor, support))
        f.create_group("SubgridScheme")
        _set_attrs(f.create_group("Cosmology"), {"Cosmological run": np.array([0], dtype=np.int32)})
        _particles(f.create_group("PartType0"), s, lo, h_factor, run.units)
    fields = [(name, np.asarray(s[field]).shape) for name, field, _, _ in DATASETS if field in s]
    _write_xdmf(path, s.n, fields, s.time)
    return path


def _write_xdmf(path, n, datasets, time):
    """ParaView's way into the file: the particles as a polyvertex grid with
    every PartType0 dataset as an attribute (as SWIFT's own .xmf files)."""
    import os

    h5 = os.path.basename(path)
    lines = [
        '<?xml version="1.0" ?>',
        '<Xdmf Version="3.0">',
        " <Domain>",
        '  <Grid Name="PartType0" GridType="Uniform">',
        f'   <Time Value="{time!r}"/>',
        f'   <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>',
        '   <Geometry GeometryType="XYZ">',
        f'    <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" Format="HDF">{h5}:/PartType0/Coordinates</DataItem>',
        "   </Geometry>",
    ]
    for name, shape in datasets:
        if name == "Coordinates":
            continue
        kind = "Vector" if len(shape) == 2 else "Scalar"
        dims = " ".join(str(x) for x in shape)
        number = "UInt" if name == "ParticleIDs" else "Float"
        lines += [
            f'   <Attribute Name="{name}" AttributeType="{kind}" Center="Node">',
            f'    <DataItem Dimensions="{dims}" NumberType="{number}" Precision="8" Format="HDF">{h5}:/PartType0/{name}</DataItem>',
            "   </Attribute>",
        ]
    lines += ["  </Grid>", " </Domain>", "</Xdmf>", ""]
    with open(os.path.splitext(path)[0] + ".xmf", "w") as f:
        f.write("\n".join(lines))


def main(argv=None):
    """`python -m spmhd.swift RUN.mcap [--frame N|all] --out DIR`: the frames
    as DIR/RunName_NNNN.hdf5 (+ .xmf), as SWIFT names its snapshots."""
    import argparse
    import os

    from .run import open as open_run

    p = argparse.ArgumentParser(
        prog="python -m spmhd.swift", description=main.__doc__.split(":", 1)[1].strip()
    )
    p.add_argument("recording")
    p.add_argument("--frame", default="last", help="a frame index, 'last' (default) or 'all'")
    p.add_argument("--out", required=True, help="folder for the .hdf5 and .xmf files (created if missing)")
    a = p.parse_args(argv)
    run = open_run(a.recording)
    if a.frame == "all":
        frames = range(len(run.frames))
    elif a.frame == "last":
        frames = [len(run.frames) - 1]
    else:
        try:
            frames = [run._index(int(a.frame))]
        except ValueError:
            p.error(f"--frame {a.frame!r}: give a frame index, 'last' or 'all'")
        except IndexError as e:
            p.error(str(e))
    os.makedirs(a.out, exist_ok=True)
    name = run.params["IO"]["RunName"]
    for i in frames:
        path = os.path.join(a.out, f"{name}_{i:04d}.hdf5")
        write(run, i, path)
        print(f"frame {i} (t = {run.frames[i].time:.6g}) -> {path}")


if __name__ == "__main__":
    main()
