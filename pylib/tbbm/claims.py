# SPDX-License-Identifier: GPL-2.0-only
"""Measurements behind the paper's claims (Chen et al. 2022, Figs 9-20), each a number from a
run folder (``tbbm.analysis.Run``) or a thermo table; ``tbbm.validate`` turns them into verdicts.

Every function returns plain numbers (a dict), so a verdict can be recomputed from the stored
``validation.json`` and a test can check a measurement on a small run.
"""

from __future__ import annotations

import numpy as np

from .analysis import Run
from .layout import BOND_COLUMNS

#: index of each column of a ``compute tbbm/bond/local`` row (``Run.bond_snapshots``) by name
BOND = {name: k for k, name in enumerate(BOND_COLUMNS)}
#: the columns of the per-bond samples that `near_strength_counts` reads, by their BOND_COLUMNS
#: names, in the order ``tbbm.validate`` dumps them
STRENGTH_SAMPLE_COLUMNS = ("id_a", "id_b", "sigma_t", "sigma_s", "str_t", "str_s", "state")
SAMPLE = {name: k for k, name in enumerate(STRENGTH_SAMPLE_COLUMNS)}


def smooth(v: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average over `width` samples (the edges average what they have)."""
    if width <= 1 or len(v) < 2:
        return np.asarray(v, dtype=float)
    k = np.ones(width)
    return np.convolve(v, k, mode="same") / np.convolve(np.ones(len(v)), k, mode="same")


def damage_timing(run: Run) -> dict:
    """Figs 9, 13a: when the bonds break.  Times after first contact (s) of the median break and
    the fraction of all breaks that happen by 0.25 ms, by 1 ms and in the second half of the run."""
    b = run.breaks()
    t = b.time - run.t0
    end = float(run.thermo()["Step"][-1] * run.dt - run.t0)
    n = len(t)
    frac = (lambda cut: float((t <= cut).sum() / n) if n else float("nan"))
    return {"breaks": n, "t_median": float(np.median(t)) if n else float("nan"), "end": end,
            "by_0.25ms": frac(0.25e-3), "by_1ms": frac(1e-3),
            "second_half": float((t > 0.5 * end).sum() / n) if n else float("nan")}


def initial_heights(run: Run) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(initial positions by atom ID index, atom IDs, lowest z, agglomerate diameter) of a run."""
    data = run.data()
    x = data.positions
    z0 = float((x[:, 2] - 0.5 * data.diameters).min())
    diam = float((x[:, 2] + 0.5 * data.diameters).max() - z0)
    return x, data.ids, z0, diam


def broken_bond_heights(run: Run) -> np.ndarray:
    """Initial heights of the broken bonds' midpoints above the agglomerate's lowest point, as
    fractions of its diameter (0: bottom, 1: top)."""
    x, ids, z0, diam = initial_heights(run)
    b = run.final_bonds()
    broken = ~b.intact
    ia = np.searchsorted(ids, b.id_a[broken])
    ib = np.searchsorted(ids, b.id_b[broken])
    return (0.5 * (x[ia, 2] + x[ib, 2]) - z0) / diam


def localisation(run: Run, threshold: float = 0.1) -> dict:
    """Figs 9-12: where the damage is.  Fractions of the broken bonds and of the damaged particles
    (damage >= threshold, last frame) in the lower half of the agglomerate (initial coordinates),
    the largest surviving fragment, and the horizontal reach of the damaged particles in four
    height slices of the fracture zone, also as a share of the agglomerate's own reach at that
    height (a cone standing on the contact narrows upwards relative to the sphere)."""
    h = broken_bond_heights(run)
    frames = run._all_frames()
    x0, damage = frames[0][1], frames[-1][2]["damage"]
    _, _, z0, diam = initial_heights(run)
    sel = damage >= threshold
    zone = run.fracture_zone(threshold)
    p = x0[sel]
    reach, share = [], []
    if sel.sum() >= 8 and zone.height > 0:
        axis = np.median(p[:, :2], axis=0)
        r = np.linalg.norm(p[:, :2] - axis, axis=1)
        r_all = np.linalg.norm(x0[:, :2] - axis, axis=1)
        edges = np.linspace(p[:, 2].min(), zone.height, 5)
        for lo, hi in zip(edges[:-1], edges[1:]):
            s = (p[:, 2] >= lo) & (p[:, 2] <= hi)
            s_all = (x0[:, 2] >= lo) & (x0[:, 2] <= hi)
            reach.append(float(np.percentile(r[s], 95)) if s.sum() >= 3 else float("nan"))
            # the same against the agglomerate's own width at that height (a sphere widens upwards)
            width = float(np.percentile(r_all[s_all], 95)) if s_all.sum() >= 3 else float("nan")
            share.append(reach[-1] / width if width > 0 else float("nan"))
    fr = run.fragments()
    return {"broken_lower_half": float((h < 0.5).mean()) if len(h) else float("nan"),
            "broken_upper_quarter": float((h > 0.75).mean()) if len(h) else float("nan"),
            "damaged_particles": int(sel.sum()),
            "damaged_lower_half": float(((p[:, 2] - z0) / diam < 0.5).mean()) if sel.any() else float("nan"),
            "largest_fraction": fr.largest_fraction, "fragments": fr.count,
            "zone_height": zone.height, "zone_base_radius": zone.base_radius, "zone_half_angle": zone.half_angle,
            "slice_reach": reach, "slice_share": share, "diameter": diam}


def energy_history(t: np.ndarray, ke: np.ndarray, rot: np.ndarray, window: int = 5) -> dict:
    """Fig 13b-c: the translational kinetic energy lost by 0.5 ms, and the rotational energy's
    course: its peak and, before the peak, the deepest dip below an earlier maximum (smoothed over
    `window` samples; relative depth 0 if it never dips)."""
    after = t >= 0
    t, ke, rot = t[after], ke[after], smooth(rot[after], window)
    k_half = int(np.searchsorted(t, 0.5e-3))
    lost = 1 - ke[min(k_half, len(ke) - 1)] / ke[0] if len(ke) else float("nan")
    kp = int(np.argmax(rot))
    running = np.maximum.accumulate(rot[:kp + 1])
    depth = np.where(running > 0, 1 - rot[:kp + 1] / np.where(running > 0, running, 1), 0.0)
    kd = int(np.argmax(depth)) if kp > 0 else 0
    k_before = int(np.argmax(rot[:kd + 1])) if kd > 0 else 0
    return {"ke_lost_by_0.5ms": float(lost), "rot_peak": float(rot[kp]), "rot_peak_t": float(t[kp]),
            "rot_dip_depth": float(depth[kd]), "rot_dip_t": float(t[kd]), "rot_before_dip_t": float(t[k_before]),
            "rot_peak_over_ke0": float(rot[kp] / ke[0])}


def damage_rate_vs_displacement(t: np.ndarray, broken: np.ndarray, z_com: np.ndarray, created: int,
                                window: int = 5) -> dict:
    """Fig 14: the bond damage rate (broken / created per second, smoothed) against the
    agglomerate's displacement.  Returns the series and where the rate peaks: the paper's account
    is a rate that first grows with the contact area, then falls."""
    after = t >= 0
    t, broken, z = t[after], broken[after], z_com[after]
    rate = smooth(np.gradient(broken / max(created, 1), t), window)
    disp = z[0] - z
    k = int(np.argmax(rate))
    tail = rate[int(0.9 * len(rate)):]
    return {"t": t, "displacement": disp, "rate": rate, "peak_rate": float(rate[k]), "peak_t": float(t[k]),
            "peak_displacement": float(disp[k]), "rate_at_first": float(rate[0]),
            "rate_at_end": float(tail.mean()) if len(tail) else float("nan")}


def failure_modes(run: Run) -> dict:
    """Fig 17: broken bonds by mode at the end."""
    b = run.final_bonds()
    out = {m: int((b.state == k).sum()) for k, m in ((1, "tension"), (2, "shear"), (3, "compression"), (4, "flip"))}
    out["created"] = int(len(b.state))
    return out


def rose_at(run: Run, time: float) -> dict:
    """Fig 19 from the per-bond dump nearest `time` after first contact: mean tensile and
    compressive member force and mean shear force of the intact bonds by elevation of the bond
    axis from the plane (9 sectors of 10 deg)."""
    from .analysis import elevation_rose  # noqa: PLC0415

    snaps = run.bond_snapshots()
    k = int(np.argmin([abs(t - time) for t, _ in snaps]))
    t, a = snaps[k]
    b = a[a[:, BOND["state"]] == 0]    # the intact bonds
    n = b[:, [BOND["nx"], BOND["ny"], BOND["nz"]]]
    centres, mean_t, mean_c = elevation_rose(n, b[:, BOND["N"]])
    _, mean_s, _ = elevation_rose(n, b[:, BOND["shear"]])      # shear force is >= 0: all in the "tensile" sum
    deg = np.degrees(centres)
    return {"time": float(t), "elevation_deg": deg.tolist(), "tension": mean_t.tolist(),
            "compression": mean_c.tolist(), "shear": mean_s.tolist(),
            "compression_max_at": float(deg[int(np.argmax(mean_c))]),
            "compression_min_at": float(deg[int(np.argmin(mean_c))]),
            "tension_max_at": float(deg[int(np.argmax(mean_t))]),
            "shear_over_tension": float(np.mean(mean_s) / max(np.mean(mean_t), 1e-300))}


def stress_field_at(run: Run, time: float) -> dict:
    """Fig 20b: the coarse-grained maximum principal stress on the vertical plane through the
    agglomerate's centre at the atom frame nearest `time`: where its most compressive and most
    tensile values are (height above the plane and distance from the axis), against the
    fracture zone's height."""
    from .fields import coarse_grain, max_principal  # noqa: PLC0415

    cols = ("radius", "sxx", "syy", "szz", "sxy", "sxz", "syz")
    frames = list(run.frames(cols))
    k = int(np.argmin([abs(f[0] - time) for f in frames]))
    t, x, c = frames[k]
    width = 1.5 * 2 * float(np.mean(c["radius"]))
    centre = x.mean(axis=0)
    f = coarse_grain(x, np.column_stack([c[n] for n in cols[1:]]), width, centre, normal_axis=1, n=61)
    s1 = max_principal(f.values)
    filled = np.isfinite(s1) & (np.abs(s1) > 0)
    s1 = np.where(filled, s1, np.nan)
    kc = np.unravel_index(np.nanargmin(s1), s1.shape)
    kt = np.unravel_index(np.nanargmax(s1), s1.shape)
    zone = run.fracture_zone()
    return {"time": float(t), "min_stress": float(s1[kc]), "min_at_height": float(f.v[kc[0]]),
            "min_at_radius": float(abs(f.u[kc[1]] - centre[0])), "max_stress": float(s1[kt]),
            "max_at_height": float(f.v[kt[0]]), "max_at_radius": float(abs(f.u[kt[1]] - centre[0])),
            "zone_height": zone.height, "zone_base_radius": zone.base_radius}


def near_strength_counts(frames: list[tuple[float, np.ndarray]], fraction: float = 0.8,
                         mean_strength: float | None = None) -> dict:
    """Fig 18 under three readings of "bonds that reached 80 % of max tensile strength", from
    per-bond samples (time, rows of the columns STRENGTH_SAMPLE_COLUMNS: id_a, id_b, sigma_T,
    sigma_S, sigma_T,b, sigma_S,b, state):

    * ``own``: intact bonds whose tensile stress is at least `fraction` of their own strength now
      (``compute tbbm/bonds`` value 5, what the reports count);
    * ``mean``: ... of `mean_strength` (the nominal 23 MPa) instead of their own;
    * ``ever``: intact bonds that have reached `fraction` of their own strength at some sample so
      far (a history: it falls only as such bonds break)."""
    t_out, own, mean, ever = [], [], [], []
    seen: set[tuple[int, int]] = set()
    for t, a in frames:
        if a.size == 0:
            continue
        ids = a[:, [SAMPLE["id_a"], SAMPLE["id_b"]]].astype(np.int64)
        sigma_t = a[:, SAMPLE["sigma_t"]]
        intact = a[:, SAMPLE["state"]] == 0
        hot = intact & (sigma_t >= fraction * a[:, SAMPLE["str_t"]])
        for i, j in ids[hot]:
            seen.add((int(i), int(j)))
        keys = [(int(i), int(j)) for i, j in ids[intact]]
        t_out.append(t)
        own.append(int(hot.sum()))
        mean.append(int((intact & (sigma_t >= fraction * (mean_strength or 0.0))).sum()) if mean_strength else 0)
        ever.append(sum(1 for key in keys if key in seen))
    return {"t": np.array(t_out), "own": np.array(own), "mean": np.array(mean), "ever": np.array(ever)}


def peaks(t: np.ndarray, v: np.ndarray, window: int = 1, split: float = 0.15e-3) -> dict:
    """The largest value of a series (smoothed over `window` samples) and its time, overall, before
    `split` and after it (the count of Fig 18 has an early and a late peak here)."""
    s = smooth(np.asarray(v, dtype=float), window)

    def best(mask):
        if not mask.any():
            return float("nan"), float("nan")
        k = np.nonzero(mask)[0][int(np.argmax(s[mask]))]
        return float(s[k]), float(t[k])

    allm = t >= 0
    p, tp = best(allm)
    p1, t1 = best(allm & (t < split))
    p2, t2 = best(t >= split)
    return {"peak": p, "peak_t": tp, "early_peak": p1, "early_peak_t": t1, "late_peak": p2, "late_peak_t": t2}


def run_verdicts(timing: dict, loc: dict, energy: dict, modes: dict) -> list[tuple[str, str, str, bool, str]]:
    """The paper's claims that one impact run decides by itself (the damage timing, where the
    damage is, the fracture cone, the kinetic energy's early drop, the failure modes), from the
    measurements above: (figure, claim, measured, reproduced, criterion) each, from the rows of
    ``tbbm.verdicts.RUN_ROWS``.  tbbm validate judges the paper's run with them,
    bench/handover_rules.py each run of its study."""
    from .verdicts import RUN_ROWS  # noqa: PLC0415

    nums = {"timing": timing, "localisation": loc, "energy": energy, "modes": modes}
    return [(figure, claim, *metric(nums), criterion) for figure, claim, criterion, metric in RUN_ROWS]
