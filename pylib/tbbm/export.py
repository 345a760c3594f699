# SPDX-License-Identifier: GPL-2.0-only
"""Pictures and 3D files of a run: particles coloured by damage (the paper's
Figs 9-11) as PNG, and legacy VTK files of particles and bonds that ParaView and
OVITO open."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .analysis import Run


def damage_snapshots(run: Run, path: Path, times_ms: tuple[float, ...] | None = None,
                     slab: float | None = None) -> Path:
    """Front views (x-z) of a central slab |y - y_c| < slab/2 (default: one mean diameter),
    particles drawn at their size and coloured by their damage ratio, at the dump frames nearest
    `times_ms` (default: four frames spread over the run)."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    frames = list(run.frames(("radius", "damage")))
    t = np.array([f[0] for f in frames]) * 1e3
    if times_ms is None:
        pick = np.unique(np.linspace(0, len(frames) - 1, 4).round().astype(int))
    else:
        pick = np.unique([int(np.argmin(np.abs(t - tm))) for tm in times_ms])
    from matplotlib.collections import EllipseCollection  # noqa: PLC0415

    fig, axes = plt.subplots(1, len(pick), figsize=(3.4 * len(pick) + 1, 3.6), squeeze=False,
                             constrained_layout=True)
    yc = frames[0][1][:, 1].mean()
    if slab is None:
        slab = 2.0 * float(np.mean(frames[0][2]["radius"]))
    for ax, k in zip(axes[0], pick):
        _, x, c = frames[k]
        sel = np.abs(x[:, 1] - yc) < slab / 2
        d = 2e3 * c["radius"][sel]    # circles of the particles' true size, in mm
        sc = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=x[sel][:, [0, 2]] * 1e3,
                               offset_transform=ax.transData, cmap="jet", edgecolors="k", linewidths=0.2)
        sc.set_array(c["damage"][sel])
        sc.set_clim(0, 1)
        ax.add_collection(sc)
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set(title=f"t = {t[k]:.2f} ms", xlabel="x (mm)")
    axes[0][0].set_ylabel("z (mm)")
    fig.colorbar(sc, ax=axes[0].tolist(), label="damage ratio", shrink=0.9)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def bond_network(run: Run, path: Path, slab: float | None = None) -> Path:
    """Figs 15-16: (left) the bond network of a central slab in the initial geometry, intact bonds
    blue, broken ones red; (right) every failure at its bond's midpoint, front view, coloured by
    the time it broke."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.collections import LineCollection  # noqa: PLC0415


    data = run.data()
    x = data.positions
    index = {int(i): k for k, i in enumerate(data.ids)}
    b = run.final_bonds()
    ia = np.array([index[int(i)] for i in b.id_a], dtype=int)
    ib = np.array([index[int(i)] for i in b.id_b], dtype=int)
    yc = x[:, 1].mean()
    slab = slab if slab is not None else 2.0 * float(np.mean(data.radii))
    sel = (np.abs(x[ia, 1] - yc) < slab / 2) & (np.abs(x[ib, 1] - yc) < slab / 2)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.4), constrained_layout=True)
    for broken, colour, lw in ((False, "tab:blue", 0.6), (True, "tab:red", 1.2)):
        m = sel & ((b.state != 0) == broken)
        seg = np.stack([x[ia[m]][:, [0, 2]], x[ib[m]][:, [0, 2]]], axis=1) * 1e3
        ax[0].add_collection(LineCollection(seg, colors=colour, linewidths=lw,
                                            label=f"{'broken' if broken else 'intact'} ({m.sum()})"))
    ax[0].autoscale_view()
    ax[0].set_aspect("equal")
    ax[0].set(xlabel="x (mm)", ylabel="z (mm)", title="bond network, central slab (Fig 15)")
    ax[0].legend(loc="upper right", fontsize=8)
    brk = run.breaks()
    if len(brk):
        sc = ax[1].scatter(brk.x * 1e3, brk.z * 1e3, c=(brk.time - run.t0) * 1e3, s=4, cmap="viridis")
        fig.colorbar(sc, ax=ax[1], label="break time after contact (ms)")
    ax[1].set_aspect("equal")
    ax[1].set(xlabel="x (mm)", ylabel="z (mm)", title=f"{len(brk)} failures at their midpoints (Fig 16)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_vtk(run: Run, outdir: Path) -> tuple[Path, Path]:
    """`particles.vtk` (points with radius and damage of the last dump frame) and `bonds.vtk`
    (lines between bonded particles of the data file's positions, with state 0 intact, 1-4 broken)."""

    outdir.mkdir(parents=True, exist_ok=True)
    *_, (t, x, c) = run.frames(("radius", "damage"))
    n = len(x)
    p = outdir / "particles.vtk"
    with open(p, "w") as fh:
        fh.write(f"# vtk DataFile Version 3.0\ntbbm particles at t = {t:.6g} s after contact\nASCII\n"
                 f"DATASET POLYDATA\nPOINTS {n} double\n")
        np.savetxt(fh, x, fmt="%.9g")
        fh.write(f"VERTICES {n} {2 * n}\n")
        np.savetxt(fh, np.column_stack([np.ones(n, int), np.arange(n)]), fmt="%d")
        fh.write(f"POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default\n")
        np.savetxt(fh, c["radius"], fmt="%.9g")
        fh.write("SCALARS damage double 1\nLOOKUP_TABLE default\n")
        np.savetxt(fh, c["damage"], fmt="%.9g")

    data = run.data()
    index = {int(i): k for k, i in enumerate(data.ids)}
    b = run.final_bonds()
    ia = np.array([index[int(i)] for i in b.id_a], dtype=int)
    ib = np.array([index[int(i)] for i in b.id_b], dtype=int)
    m = len(ia)
    q = outdir / "bonds.vtk"
    with open(q, "w") as fh:
        fh.write(f"# vtk DataFile Version 3.0\ntbbm bonds (initial geometry; state at the end)\nASCII\n"
                 f"DATASET POLYDATA\nPOINTS {len(data.ids)} double\n")
        np.savetxt(fh, data.positions, fmt="%.9g")
        fh.write(f"LINES {m} {3 * m}\n")
        np.savetxt(fh, np.column_stack([np.full(m, 2), ia, ib]), fmt="%d")
        fh.write(f"CELL_DATA {m}\nSCALARS state int 1\nLOOKUP_TABLE default\n")
        np.savetxt(fh, b.state, fmt="%d")
    return p, q
