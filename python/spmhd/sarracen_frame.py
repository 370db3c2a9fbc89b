"""A snapshot as a sarracen `SarracenDataFrame`, with our own kernel, so that
sarracen's `render`, `sph_interpolate` and cross-sections use the weights
the engine used (`pip install "./python[sarracen]"`).

sarracen takes h as the kernel's argument q = r/h, as we do: our Gaussian
exp(-q²) cut at q = 3, the M4 cubic spline and Wendland C2 of support 2 are
given to it as kernels with those radii, normalised in each dimension.
A periodic box is padded with images of the particles within one kernel
radius of its faces, so a rendering of the box has no edge deficit.
"""

import math

import numpy as np

from .swift import KERNELS, trapezoid


def _norms(kernel_name):
    """1 / ∫ f(q) d^d q for d = 1, 2, 3 (the shape cut at its support)."""
    shape, support = KERNELS[kernel_name]
    q = np.linspace(0.0, support, 200001)
    f = shape(q)
    surface = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}
    return tuple(1.0 / (surface[d] * trapezoid(f * q ** (d - 1), q)) for d in (1, 2, 3))


def kernel(kernel_name):
    """The sarracen kernel of one of our kernels."""
    from numba import njit
    from sarracen.kernels import BaseKernel

    n1, n2, n3 = _norms(kernel_name)
    # sarracen calls w with a number and, integrating the column kernel,
    # with arrays: the shapes are written with masks, as its own kernels are.
    if kernel_name == "Gaussian":

        @njit(fastmath=True)
        def w(q, ndim):
            norm = n1 if ndim == 1 else n2 if ndim == 2 else n3
            return norm * np.exp(-q * q) * (q < 3.0) * (0.0 <= q)

        radius = 3.0
    elif kernel_name == "cubic spline":

        @njit(fastmath=True)
        def w(q, ndim):
            norm = n1 if ndim == 1 else n2 if ndim == 2 else n3
            inner = (1.0 - 1.5 * q * q + 0.75 * q * q * q) * (q < 1.0)
            outer = 0.25 * (2.0 - q) ** 3 * (1.0 <= q) * (q < 2.0)
            return norm * (inner + outer) * (0.0 <= q)

        radius = 2.0
    elif kernel_name == "Wendland C2":

        @njit(fastmath=True)
        def w(q, ndim):
            norm = n1 if ndim == 1 else n2 if ndim == 2 else n3
            return norm * (1.0 - 0.5 * q) ** 4 * (1.0 + 2.0 * q) * (q < 2.0) * (0.0 <= q)

        radius = 2.0
    else:
        raise ValueError(f"kernel {kernel_name!r}: sarracen export knows {', '.join(KERNELS)}")

    class EngineKernel(BaseKernel):
        f"""The engine's {kernel_name} kernel."""

        @staticmethod
        def get_radius():
            return radius

    EngineKernel.w = staticmethod(w)
    return EngineKernel()


def frame(run, i, periodic_images=True):
    """Frame i of `run` as a SarracenDataFrame (columns x, y[, z], vx, vy,
    vz, m, h, rho, P, u, Bx, By, Bz, psi, divB, id; params time, gamma, box).

    `periodic_images`: True pads every periodic axis with images, False none,
    a string ("xz") only those axes; a projection along y wants "xz", or
    the column would count the images beyond the box along the sight line."""
    import pandas as pd
    from sarracen import SarracenDataFrame

    s = run.snapshot(i)
    info = run.info
    dim = int(info["dim"])
    columns = {}
    axes = "xyz"[:dim]
    for k, a in enumerate(axes):
        columns[a] = s["pos"][:, k]
    for k, a in enumerate("xyz"):
        columns["v" + a] = s["vel"][:, k]
        columns["B" + a] = s["B"][:, k]
    columns.update(
        m=s["mass"],
        h=s["h"],
        rho=s["rho"],
        P=s["P"],
        u=s["u"],
        psi=s["psi"],
        divB=s["divB"],
        id=s["id"].astype(np.int64),
    )
    df = pd.DataFrame(columns)
    lo = np.array(info["box_lo"][:dim])
    hi = np.array(info["box_hi"][:dim])
    k = kernel(info["kernel"]["name"])
    padded = axes if periodic_images is True else (periodic_images or "")
    if set(padded) - set(axes):
        raise ValueError(f"periodic_images={periodic_images!r}: this run's axes are {axes!r}")
    if padded:
        reach = k.get_radius() * float(df["h"].max())
        for d, a in enumerate(axes):
            if not info["periodic"][d] or a not in padded:
                continue
            width = hi[d] - lo[d]
            near_lo = df[df[a] < lo[d] + reach].copy()
            near_hi = df[df[a] > hi[d] - reach].copy()
            near_lo[a] += width
            near_hi[a] -= width
            df = pd.concat([df, near_lo, near_hi], ignore_index=True)
    params = {"time": s.time, "gamma": info.get("gamma"), "box_lo": lo, "box_hi": hi, "problem": run.problem}
    sdf = SarracenDataFrame(df, params=params)
    sdf.kernel = k
    return sdf
