# SPDX-License-Identifier: GPL-2.0-only
"""Breakage probability against mass-specific impact energy: ``tbbm breakage SWEEP``.

The runs of a velocity sweep (``tbbm sweep --vary velocity=... --seeds N``) are counted as
broken or not, and the breakage probability is fitted by Vogel & Peukert's master curve
(Vogel L, Peukert W, Powder Technol 129 (2003) 101-110)

    S = 1 - exp(-f_mat * x * k * (W_m,kin - W_m,min))  for W_m,kin > W_m,min, else 0,

x the agglomerate size (m), k the number of impacts, W_m,kin = v^2 / 2 the mass-specific
kinetic energy (J/kg), f_mat (kg J^-1 m^-1) and W_m,min (J/kg) the material parameters.

**Broken** (:func:`is_broken`): the largest fragment (intact-bond cluster, ``largest_fraction``
of the run's analysis.json) holds less than ``threshold`` (default 0.9) of the agglomerate's
mass.  Every output states the threshold.

**Size** x: the diameter of the sphere about the centre of mass that encloses every particle
of the run's agglomerate.data (the agglomerate as it was placed, before the impact).

**Fit** (:func:`fit_master_curve`): maximum likelihood on the binary outcome of every run
(Bernoulli with p = S), standard errors from the observed information (the analytic Hessian of
the log-likelihood at the maximum), 95 % intervals and the curve's band from the profile
likelihood.  Data that cannot determine the two parameters (every run broken, none broken, one
energy, outcomes separated by energy) raise :class:`FitUndetermined` saying so.

Nothing is run again: the numbers come from the runs' params.json, analysis.json and
agglomerate.data.  Output, in the sweep folder: ``breakage.csv`` (per velocity),
``breakage.md`` and ``breakage.png``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy import optimize, stats

from .errors import UserError

DEFAULT_THRESHOLD = 0.9
LEVEL = 0.95
#: runs of one fit may differ only in these values of params.json (and the seeds)
FREE_VALUES = ("velocity", "impacts", "bonds.seed", "packing.seed")
REFERENCE = ("Vogel L, Peukert W (2003) Breakage behaviour of different materials - construction of a "
             "mastercurve for the breakage probability. Powder Technology 129:101-110")
F_UNIT = "kg J^-1 m^-1"
W_UNIT = "J/kg"
# the joint profile-likelihood region is sampled on this many points per parameter
_REGION_GRID = 161
# the search for W_m,min reaches this many times the highest energy below zero
_W_LOW = 10.0


class FitUndetermined(UserError):
    """The outcomes cannot determine f_mat and W_m,min (the message says why)."""


# --------------------------------------------------------------------------------
# the definition and the model
# --------------------------------------------------------------------------------
def check_threshold(threshold: float) -> float:
    if not (isinstance(threshold, (int, float)) and 0.0 < threshold <= 1.0):
        raise UserError(f"--threshold must be in (0, 1] (a mass fraction of the largest fragment), got {threshold}")
    return float(threshold)


def is_broken(largest_fraction: float, threshold: float = DEFAULT_THRESHOLD) -> bool:
    """An agglomerate is broken when its largest fragment holds less than `threshold` of its mass."""
    return bool(largest_fraction < threshold)


def definition(threshold: float) -> str:
    """The definition of broken, as every output states it."""
    return (f"broken: the largest fragment (intact-bond cluster) holds less than {threshold:g} of the "
            f"agglomerate's mass (largest_fraction < {threshold:g})")


def master_curve(energy, f_mat: float, w_min: float, size, impacts=1) -> np.ndarray:
    """Vogel & Peukert's S = 1 - exp(-f_mat x k (W - W_min)) for W > W_min, else 0 (`energy` W in
    J/kg, `size` x in m, `impacts` k)."""
    u = np.asarray(size, dtype=float) * np.asarray(impacts, dtype=float) * \
        (np.asarray(energy, dtype=float) - w_min)
    return np.where(u > 0, -np.expm1(-f_mat * np.maximum(u, 0.0)), 0.0)


def wilson_interval(broken: int, runs: int, level: float = LEVEL) -> Tuple[float, float]:
    """Wilson score interval of a binomial proportion `broken` / `runs`."""
    ci = stats.binomtest(int(broken), int(runs)).proportion_ci(confidence_level=level, method="wilson")
    return float(ci.low), float(ci.high)


# --------------------------------------------------------------------------------
# the likelihood: runs of equal x k and W pooled (the Bernoulli likelihood is their product)
# --------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Groups:
    a: np.ndarray    # x k (m)
    w: np.ndarray    # W_m,kin (J/kg)
    n: np.ndarray    # runs
    b: np.ndarray    # broken runs

    @classmethod
    def of(cls, energy, size, impacts, broken) -> "_Groups":
        w, x, k, y = np.broadcast_arrays(np.asarray(energy, dtype=float), np.asarray(size, dtype=float),
                                         np.asarray(impacts, dtype=float), np.asarray(broken, dtype=bool))
        a, w, y = (x * k).ravel(), w.ravel(), y.ravel()
        keys, inverse = np.unique(np.column_stack([a, w]), axis=0, return_inverse=True)
        inverse = inverse.ravel()
        n = np.bincount(inverse, minlength=len(keys)).astype(float)
        b = np.bincount(inverse, weights=y.astype(float), minlength=len(keys))
        return cls(keys[:, 0], keys[:, 1], n, b)


def _loglik(g: _Groups, f_mat, w_min) -> np.ndarray:
    """Log-likelihood at (f_mat, w_min), broadcast over their shapes."""
    f = np.asarray(f_mat, dtype=float)[..., None]
    u = g.a * (g.w - np.asarray(w_min, dtype=float)[..., None])
    t = f * np.maximum(u, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        hit = np.where(g.b > 0, g.b * np.log(-np.expm1(-t)), 0.0)    # -inf for a broken run at u <= 0
    return np.sum(hit - (g.n - g.b) * t, axis=-1)


def log_likelihood(f_mat: float, w_min: float, energy, size, impacts, broken) -> float:
    """Bernoulli log-likelihood of the outcomes `broken` (one per run) under the master curve."""
    return float(_loglik(_Groups.of(energy, size, impacts, broken), f_mat, w_min))


def _best_f(g: _Groups, w_min: float) -> float:
    """The f_mat of most likelihood at a given W_min: the root of d loglik / d f, which falls
    monotonically in f (the log-likelihood is concave in f)."""
    u = g.a * (g.w - w_min)
    on = u > 0
    u, n, b = u[on], g.n[on], g.b[on]

    def slope(s: float) -> float:
        with np.errstate(over="ignore"):    # e^t beyond the floats: that run's term is 0
            t = math.exp(s) * u
            return float(np.sum(b * u / np.expm1(t)) - np.sum((n - b) * u))

    lo, hi = -math.log(u.max()) - 5.0, -math.log(u.min()) + 5.0
    for _ in range(100):    # a broken and an unbroken run with u > 0 bound the root
        if slope(lo) > 0:
            break
        lo -= 10.0
    for _ in range(100):
        if slope(hi) < 0:
            break
        hi += 10.0
    return math.exp(optimize.brentq(slope, lo, hi, xtol=1e-13))


def _hessian(g: _Groups, f: float, w_min: float) -> np.ndarray:
    """Hessian of the negative log-likelihood in (f_mat, W_min), from its closed form."""
    u = g.a * (g.w - w_min)
    on = u > 0
    a, u, n, b = g.a[on], u[on], g.n[on], g.b[on]
    t = f * u
    with np.errstate(over="ignore"):
        q = b / (4.0 * np.sinh(0.5 * t) ** 2)      # -d2 loglik / dt2 = b e^t / (e^t - 1)^2
        dl = b / np.expm1(t) - (n - b)              # d loglik / dt
    h_ff = np.sum(q * u * u)
    h_ww = np.sum(q * f * f * a * a)
    h_fw = -np.sum(q * u * f * a) + np.sum(dl * a)
    return np.array([[h_ff, h_fw], [h_fw, h_ww]])


# --------------------------------------------------------------------------------
# the fit
# --------------------------------------------------------------------------------
@dataclass
class BreakageFit:
    """Maximum-likelihood estimate of (f_mat, W_m,min) with its uncertainty."""

    f_mat: float                       # kg J^-1 m^-1
    w_min: float                       # J/kg
    se_f_mat: float                    # observed information; nan where it does not apply
    se_w_min: float
    covariance: np.ndarray             # inverse observed information (nan where it does not apply)
    f_mat_interval: Tuple[float, float]    # profile likelihood at `level`; nan: not bounded in the search
    w_min_interval: Tuple[float, float]
    log_likelihood: float
    runs: int
    broken: int
    level: float = LEVEL
    notes: List[str] = field(default_factory=list)
    # (f_mat, W_min) inside the joint profile-likelihood region, for the band
    _region: np.ndarray = field(default=None, repr=False)

    def probability(self, energy, size, impacts=1) -> np.ndarray:
        return master_curve(energy, self.f_mat, self.w_min, size, impacts)

    def band(self, energy, size, impacts=1) -> Tuple[np.ndarray, np.ndarray]:
        """Pointwise `level` profile-likelihood band of S: its range over the parameters whose
        log-likelihood is within chi2_1(level) / 2 of the maximum."""
        e = np.atleast_1d(np.asarray(energy, dtype=float))
        lo, hi = np.empty_like(e), np.empty_like(e)
        for k in range(0, len(e), 64):    # in slices: the region holds up to 161^2 points
            s = master_curve(e[None, k:k + 64], self._region[:, :1], self._region[:, 1:], size, impacts)
            lo[k:k + 64], hi[k:k + 64] = s.min(axis=0), s.max(axis=0)
        return lo, hi


def fit_master_curve(energy: Sequence[float], size: Sequence[float], impacts: Sequence[float],
                     broken: Sequence[bool], level: float = LEVEL) -> BreakageFit:
    """Fit Vogel & Peukert's master curve to one binary outcome per run (energy W_m,kin in J/kg,
    size x in m, impacts k, broken); raise FitUndetermined where the data cannot determine it."""
    energy, broken = np.broadcast_arrays(np.asarray(energy, dtype=float), np.asarray(broken, dtype=bool))
    energy, broken = energy.ravel(), broken.ravel()
    runs, hits = int(broken.size), int(broken.sum())
    if runs == 0:
        raise FitUndetermined("no runs to fit")
    levels = np.unique(energy)
    if len(levels) < 2:
        raise FitUndetermined(f"one velocity only (W_m,kin = {levels[0]:.4g} J/kg, {hits} of {runs} runs broken): "
                              "the two parameters need at least two energies; sweep more velocities")
    if hits == 0:
        raise FitUndetermined(f"none of the {runs} runs broke (up to W_m,kin = {levels[-1]:.4g} J/kg): W_m,min lies "
                              "above the energies tried and f_mat is not determined; sweep higher velocities")
    if hits == runs:
        raise FitUndetermined(f"all {runs} runs broke (from W_m,kin = {levels[0]:.4g} J/kg): W_m,min lies below the "
                              "energies tried and f_mat is not determined; sweep lower velocities")
    w_hit, w_intact = energy[broken].min(), energy[~broken].max()
    if w_intact < w_hit:
        raise FitUndetermined(f"the outcomes are separated: every run up to W_m,kin = {w_intact:.4g} J/kg held, "
                              f"every run from {w_hit:.4g} J/kg broke, so W_m,min lies between them and f_mat is "
                              "not determined (the rise is steeper than the energy steps); sweep velocities "
                              "in between, or more seeds")
    if w_intact == w_hit:    # a step at w_hit fits every other energy exactly: the optimum is f_mat -> inf
        raise FitUndetermined(f"the outcomes change at one energy: every run below W_m,kin = {w_hit:.4g} J/kg held, "
                              "every run above it broke, so the likelihood keeps rising as W_m,min approaches "
                              f"{w_hit:.4g} J/kg with f_mat growing without bound (the rise is steeper than the "
                              "energy steps); sweep velocities in between, or more seeds")
    g = _Groups.of(energy, size, impacts, broken)
    top, low = float(w_hit), -_W_LOW * float(levels[-1])
    span = top - low

    def profile(w: float) -> float:
        return float(_loglik(g, _best_f(g, w), w))

    # the profile in W_min has corners at the energies of unbroken runs: a grid first, then Brent
    grid = np.unique(np.concatenate([np.linspace(low, top, 401)[:-1], top - span * np.logspace(-10, 0, 201),
                                     levels[levels < top]]))
    grid = grid[(grid >= low) & (grid < top)]
    prof = np.array([profile(w) for w in grid])
    k = int(np.argmax(prof))
    if k == 0:
        raise FitUndetermined(f"the likelihood keeps rising as W_m,min falls (to {low:.4g} J/kg): the breakage "
                              "probability does not fall towards 0 at the lower energies, so there is no "
                              "threshold to fit; sweep lower velocities, or more seeds")
    if k == len(grid) - 1 or top - grid[k] < 1e-8 * span:
        raise FitUndetermined(f"the likelihood keeps rising as W_m,min approaches {top:.4g} J/kg (the lowest energy "
                              "with a broken run) with f_mat growing without bound: the rise is steeper than the "
                              "energy steps; sweep velocities in between, or more seeds")
    res = optimize.minimize_scalar(lambda w: -profile(w), bounds=(grid[k - 1], grid[k + 1]), method="bounded",
                                   options={"xatol": 1e-12 * span})
    w_hat = float(res.x) if -res.fun >= prof[k] else float(grid[k])
    notes: List[str] = []
    corner = levels[(levels < top) & (np.abs(levels - w_hat) <= 1e-7 * span)]
    if len(corner):
        w_hat = float(corner[0])
        notes.append(f"the maximum lies on the corner of the likelihood at W_m,min = {w_hat:.4g} J/kg (an energy "
                     "whose runs all held): the curvature there is one-sided, so no standard errors; the "
                     "profile-likelihood intervals hold")
    f_hat = _best_f(g, w_hat)
    ll_hat = float(_loglik(g, f_hat, w_hat))
    if w_hat < 0:
        notes.append("W_m,min < 0: the outcomes show no threshold above zero energy")

    cov = np.full((2, 2), np.nan)
    if not corner.size:
        h = _hessian(g, f_hat, w_hat)
        if np.all(np.linalg.eigvalsh(h) > 0):
            cov = np.linalg.inv(h)
        else:
            notes.append("the observed information is not positive definite at the maximum: no standard errors")
    se = np.sqrt(np.diag(cov))

    drop = 0.5 * float(stats.chi2.ppf(level, 1))
    w_ci = _interval_w(grid, prof, w_hat, ll_hat - drop, profile, top)
    f_ci = _interval_f(g, f_hat, ll_hat - drop, low, top)
    region = _region(g, f_ci, w_ci, low, top, ll_hat - drop, f_hat, w_hat)
    if not math.isfinite(w_ci[0]):
        notes.append(f"the lower end of the W_m,min interval lies below the search ({low:.4g} J/kg)")
    if not math.isfinite(f_ci[0]) or not math.isfinite(f_ci[1]):
        notes.append("the f_mat interval is open (the likelihood stays within the interval's drop over six "
                     "decades of f_mat)")
    return BreakageFit(f_hat, w_hat, float(se[0]), float(se[1]), cov, f_ci, w_ci, ll_hat, runs, hits, level, notes,
                       region)


def _interval_w(grid: np.ndarray, prof: np.ndarray, w_hat: float, cut: float, profile,
                top: float) -> Tuple[float, float]:
    """Where the profile in W_min crosses `cut` either side of the maximum; where it does not
    above, the upper end is `top`, the lowest broken energy (W_min lies below it)."""
    below = np.nonzero((grid < w_hat) & (prof < cut))[0]
    above = np.nonzero((grid > w_hat) & (prof < cut))[0]
    lo = hi = math.nan
    if len(below):
        k = below[-1]
        lo = optimize.brentq(lambda w: profile(w) - cut, grid[k], min(grid[k + 1], w_hat))
    if len(above):
        k = above[0]
        hi = optimize.brentq(lambda w: profile(w) - cut, max(grid[k - 1], w_hat), grid[k])
    else:
        hi = top
    return float(lo), float(hi)


def _interval_f(g: _Groups, f_hat: float, cut: float, low: float, top: float) -> Tuple[float, float]:
    """Where the profile in f_mat (the best W_min for each f_mat, a concave problem) crosses `cut`."""
    span = top - low

    def profile(s: float) -> float:
        def nll(w: float) -> float:
            v = -float(_loglik(g, math.exp(s), w))
            return v if math.isfinite(v) else 1e300

        r = optimize.minimize_scalar(nll, bounds=(low, top - 1e-12 * span), method="bounded",
                                     options={"xatol": 1e-10 * span})
        return -float(r.fun)

    s_hat = math.log(f_hat)
    ends = []
    for sign in (-1.0, 1.0):
        step, inside, end = 0.05, s_hat, math.nan
        while step < math.log(1e6):
            s = s_hat + sign * step
            if profile(s) < cut:
                end = math.exp(optimize.brentq(lambda v: profile(v) - cut, min(inside, s), max(inside, s),
                                               xtol=1e-10))
                break
            inside, step = s, 2.0 * step
        ends.append(end)
    return ends[0], ends[1]


def _region(g: _Groups, f_ci, w_ci, low: float, top: float, cut: float, f_hat: float, w_hat: float) -> np.ndarray:
    """Points (f_mat, W_min) of the joint region within `cut` (it lies in the box of the two
    profile intervals), the maximum among them."""
    f_lo = f_ci[0] if math.isfinite(f_ci[0]) else f_hat * 1e-6
    f_hi = f_ci[1] if math.isfinite(f_ci[1]) else f_hat * 1e6
    w_lo = w_ci[0] if math.isfinite(w_ci[0]) else low
    w_hi = w_ci[1] if math.isfinite(w_ci[1]) else top
    ff, ww = np.meshgrid(np.geomspace(f_lo, f_hi, _REGION_GRID), np.linspace(w_lo, w_hi, _REGION_GRID))
    ll = _loglik(g, ff, ww)
    inside = ll >= cut
    return np.vstack([[f_hat, w_hat], np.column_stack([ff[inside], ww[inside]])])


# --------------------------------------------------------------------------------
# a sweep folder
# --------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOutcome:
    """What one analysed run of the sweep recorded."""

    name: str
    velocity: float            # m/s
    angle: float               # deg from the wall normal
    impacts: int
    size: float                # m: diameter of the bounding sphere about the centre of mass
    mass: float                # kg
    particles: int
    largest_fraction: float
    bond_damage: float
    particle_damage: float

    @property
    def energy(self) -> float:
        """Mass-specific kinetic energy W_m,kin = v^2 / 2 (J/kg)."""
        return 0.5 * self.velocity ** 2


def bounding_diameter(positions: np.ndarray, radii: np.ndarray, masses: np.ndarray) -> float:
    """Diameter of the sphere about the centre of mass that holds every particle."""
    c = np.average(positions, axis=0, weights=masses)
    return float(2.0 * np.max(np.linalg.norm(positions - c, axis=1) + radii))


def read_sweep(sweep_dir: Path) -> Tuple[List[RunOutcome], List[str]]:
    """(outcomes of the analysed runs, names of the planned runs that are not analysed)."""
    from .analysis import Run  # noqa: PLC0415
    from .sweep import status_of  # noqa: PLC0415

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise UserError(f"{sweep_dir}: no such folder")
    mf = sweep_dir / "sweep.json"
    try:
        points = json.loads(mf.read_text())["points"]
    except FileNotFoundError:
        raise UserError(f"{sweep_dir} is not a sweep folder (no sweep.json; make one with tbbm sweep)") from None
    except (ValueError, KeyError, TypeError):
        raise UserError(f"{mf} is not a sweep's plan (JSON with its points)") from None
    outcomes, skipped = [], []
    material: Optional[Dict[str, object]] = None
    for p in points:
        folder = sweep_dir / "runs" / p["name"]
        if status_of(folder) != "analysed":
            skipped.append(p["name"])
            continue
        run = Run.open(folder)
        numbers = _outcome_numbers(run, json.loads((folder / "analysis.json").read_text())["numbers"])
        values = {k: v for k, v in run.params.get("values", {}).items() if k not in FREE_VALUES}
        if material is None:
            material = values
        elif values != material:
            differ = sorted(k for k in set(values) | set(material) if values.get(k) != material.get(k))
            raise UserError(f"the runs differ in {', '.join(differ)}, not only in velocity, impacts and seeds: "
                            "the master curve is fitted to one material and agglomerate; give a sweep of one")
        s = run.params["scenario"]
        try:
            data = run.data()
        except (OSError, ValueError) as exc:
            raise UserError(f"{folder}/agglomerate.data cannot be read for the agglomerate size ({exc})") from None
        outcomes.append(RunOutcome(
            name=p["name"], velocity=float(s["velocity"]), angle=float(s.get("angle", 0.0)),
            impacts=int(s.get("impacts", 1)),
            size=bounding_diameter(data.positions, data.radii, data.masses), mass=data.total_mass,
            particles=data.n_atoms, largest_fraction=float(numbers["largest_fraction"]),
            bond_damage=float(numbers["bond_damage"]), particle_damage=float(numbers["particle_damage"])))
    if not outcomes:
        raise UserError(f"{sweep_dir}: none of its {len(points)} runs is analysed yet (finish it: run the same "
                        "tbbm sweep command again)")
    return outcomes, skipped


def _outcome_numbers(run, numbers: dict) -> dict:
    """largest_fraction, bond_damage and particle_damage of a run: as analysis.json records them,
    or where one is missing there (an analysis of an older tbbm) from the run's files."""
    out = {}
    if "largest_fraction" in numbers:
        out["largest_fraction"] = float(numbers["largest_fraction"])
    else:
        out["largest_fraction"] = run.fragments().largest_fraction
    if "bond_damage" in numbers:
        out["bond_damage"] = float(numbers["bond_damage"])
    else:
        b = run.final_bonds()
        out["bond_damage"] = (len(b.id_a) - int(b.intact.sum())) / max(len(b.id_a), 1)
    if "particle_damage" in numbers:
        out["particle_damage"] = float(numbers["particle_damage"])
    else:
        _, dmg = run.damage()
        out["particle_damage"] = float(dmg[-1]) if len(dmg) else 0.0
    return out


@dataclass
class Level:
    """The runs of one velocity (and number of impacts)."""

    velocity: float
    impacts: int
    energy: float
    runs: int
    broken: int
    probability: float
    interval: Tuple[float, float]      # Wilson, LEVEL
    size: float                        # mean x (m)
    bond_damage: Tuple[float, float]   # mean, standard deviation over the runs (0 for one run)
    particle_damage: Tuple[float, float]
    largest_fraction: Tuple[float, float]


def _mean_sd(values: Sequence[float]) -> Tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


def tabulate(outcomes: Sequence[RunOutcome], threshold: float = DEFAULT_THRESHOLD) -> List[Level]:
    """One Level per (velocity, impacts), by rising energy."""
    groups: Dict[Tuple[float, int], List[RunOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.velocity, o.impacts), []).append(o)
    table = []
    for (v, k) in sorted(groups, key=lambda key: (abs(key[0]), key[1])):
        rs = groups[(v, k)]
        hits = sum(is_broken(o.largest_fraction, threshold) for o in rs)
        table.append(Level(v, k, rs[0].energy, len(rs), hits, hits / len(rs), wilson_interval(hits, len(rs)),
                           float(np.mean([o.size for o in rs])), _mean_sd([o.bond_damage for o in rs]),
                           _mean_sd([o.particle_damage for o in rs]), _mean_sd([o.largest_fraction for o in rs])))
    return table


# --------------------------------------------------------------------------------
# the outputs
# --------------------------------------------------------------------------------
@dataclass
class BreakageResult:
    threshold: float
    outcomes: List[RunOutcome]
    skipped: List[str]
    table: List[Level]
    fit: Optional[BreakageFit]
    undetermined: Optional[str]        # why there is no fit
    paths: Dict[str, Path] = field(default_factory=dict)


CSV_COLUMNS = ["velocity_m_s", "impacts", "W_m_kin_J_kg", "runs", "broken", "S", "S_wilson_low", "S_wilson_high",
               "S_fit", "size_m", "bond_damage_mean", "bond_damage_std", "particle_damage_mean",
               "particle_damage_std", "largest_fraction_mean", "largest_fraction_std", "threshold"]


def write_breakage(sweep_dir: Path, threshold: float = DEFAULT_THRESHOLD) -> BreakageResult:
    """Read the sweep, count, fit and write breakage.csv, breakage.md and breakage.png into it."""
    threshold = check_threshold(threshold)
    sweep_dir = Path(sweep_dir)
    outcomes, skipped = read_sweep(sweep_dir)
    table = tabulate(outcomes, threshold)
    fit, why = None, None
    try:
        fit = fit_master_curve([o.energy for o in outcomes], [o.size for o in outcomes],
                               [o.impacts for o in outcomes],
                               [is_broken(o.largest_fraction, threshold) for o in outcomes])
    except FitUndetermined as exc:
        why = str(exc)
    result = BreakageResult(threshold, outcomes, skipped, table, fit, why)
    result.paths["csv"] = _write_csv(sweep_dir / "breakage.csv", result)
    result.paths["png"] = _figure(sweep_dir / "breakage.png", result)
    result.paths["md"] = _write_md(sweep_dir / "breakage.md", result)
    return result


def run_cli(sweep_dir: str | Path, threshold: float = DEFAULT_THRESHOLD) -> int:
    """``tbbm breakage``: write the outputs, print the fit; an undetermined fit is a UserError
    (after the table and figure are written)."""
    r = write_breakage(Path(sweep_dir), threshold)
    print(f"tbbm breakage: {definition(r.threshold)}")
    for lv in r.table:
        print(f"  v = {lv.velocity:g} m/s, W_m,kin = {lv.energy:.4g} J/kg: {lv.broken} of {lv.runs} broken "
              f"(S = {lv.probability:.3g}, Wilson {LEVEL:.0%} {lv.interval[0]:.3g}-{lv.interval[1]:.3g})")
    if r.skipped:
        print(f"  {len(r.skipped)} planned runs not analysed, left out: {', '.join(r.skipped)}")
    if r.fit is None:
        raise UserError(f"no fit: {r.undetermined} (table and figure in {r.paths['md']})")
    print(f"  f_mat = {_pm(r.fit.f_mat, r.fit.se_f_mat)} {F_UNIT}, W_m,min = {_pm(r.fit.w_min, r.fit.se_w_min)} "
          f"{W_UNIT}")
    for note in r.fit.notes:
        print(f"  note: {note}")
    print(f"tbbm breakage: {r.paths['md']}, {r.paths['csv']}, {r.paths['png']}")
    return 0


def _pm(v: float, se: float) -> str:
    return f"{v:.4g} ± {se:.2g}" if math.isfinite(se) else f"{v:.4g} (no standard error)"


def _interval_text(ci: Tuple[float, float]) -> str:
    lo = f"{ci[0]:.4g}" if math.isfinite(ci[0]) else "open"
    hi = f"{ci[1]:.4g}" if math.isfinite(ci[1]) else "open"
    return f"[{lo}, {hi}]"


def _fitted(fit: Optional[BreakageFit], lv: Level) -> float:
    return float(fit.probability(lv.energy, lv.size, lv.impacts)) if fit else math.nan


def _write_csv(path: Path, r: BreakageResult) -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for lv in r.table:
            w.writerow([f"{lv.velocity:g}", lv.impacts, f"{lv.energy:.6g}", lv.runs, lv.broken,
                        f"{lv.probability:.6g}", f"{lv.interval[0]:.6g}", f"{lv.interval[1]:.6g}",
                        f"{_fitted(r.fit, lv):.6g}", f"{lv.size:.6g}",
                        *[f"{v:.6g}" for v in (*lv.bond_damage, *lv.particle_damage, *lv.largest_fraction)],
                        f"{r.threshold:g}"])
    return path


def _curves(r: BreakageResult) -> List[Tuple[int, float]]:
    """(impacts, mean size of its runs) of each curve drawn."""
    ks = sorted({o.impacts for o in r.outcomes})
    return [(k, float(np.mean([o.size for o in r.outcomes if o.impacts == k]))) for k in ks]


def _figure(path: Path, r: BreakageResult) -> Path:
    from .report import _plt  # noqa: PLC0415

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    w = np.array([lv.energy for lv in r.table])
    s = np.array([lv.probability for lv in r.table])
    lo = np.array([lv.interval[0] for lv in r.table])
    hi = np.array([lv.interval[1] for lv in r.table])
    ax.errorbar(w, s, yerr=[s - lo, hi - s], fmt="o", color="k", capsize=3,
                label=f"simulated (Wilson {LEVEL:.0%} interval)")
    logx = w.min() > 0 and w.max() / w.min() > 10
    if r.fit is not None:
        f = r.fit
        if logx:    # from below the threshold (where it is positive) to above the data
            grid = np.geomspace(min(w.min(), f.w_min if f.w_min > 0 else w.min()) / 1.5, 1.5 * w.max(), 400)
        else:
            grid = np.linspace(min(0.0, f.w_min), 1.2 * w.max(), 400)
        grid = np.unique(np.append(grid, f.w_min)) if grid[0] < f.w_min < grid[-1] else grid
        for k, x in _curves(r):
            b_lo, b_hi = f.band(grid, x, k)
            lines = ax.plot(grid, f.probability(grid, x, k),
                            label=f"fit, k = {k}, x = {x * 1e3:.3g} mm: f_mat = {f.f_mat:.3g} {F_UNIT}, "
                                  f"W_m,min = {f.w_min:.3g} {W_UNIT}")
            ax.fill_between(grid, b_lo, b_hi, color=lines[0].get_color(), alpha=0.2,
                            label=f"{f.level:.0%} profile-likelihood band")
    else:
        ax.text(0.02, 0.5, "no fit: " + "\n".join(_wrap(r.undetermined or "", 60)), transform=ax.transAxes,
                fontsize=7, va="center")
    if logx:
        ax.set_xscale("log")
    ax.set(xlabel="mass-specific impact energy W_m,kin = v²/2 (J/kg)", ylabel="breakage probability S",
           ylim=(-0.03, 1.03))
    ax.set_title(f"broken: largest fragment < {r.threshold:g} of the mass", fontsize=9)
    ax.legend(fontsize=6, loc="upper left" if r.fit is None or logx else "lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _wrap(text: str, width: int) -> List[str]:
    import textwrap  # noqa: PLC0415

    return textwrap.wrap(text, width)


def _write_md(path: Path, r: BreakageResult) -> Path:
    sizes = np.array([o.size for o in r.outcomes])
    angles = sorted({o.angle for o in r.outcomes})
    text = ["# tbbm breakage: breakage probability against mass-specific impact energy", "",
            f"**Definition.** An agglomerate counts as {definition(r.threshold)}; the largest fragment is "
            "the run's `largest_fraction` (analysis.json of `tbbm analyze`).", "",
            f"**Runs.** {len(r.outcomes)} analysed runs" +
            (f"; {len(r.skipped)} planned runs not analysed, left out: {', '.join(r.skipped)}" if r.skipped else "")
            + ".", "",
            f"**Size x.** The diameter of the sphere about the centre of mass that holds every particle of the "
            f"run's agglomerate.data (before the impact): {sizes.mean() * 1e3:.4g} mm"
            + (f" (from {sizes.min() * 1e3:.4g} to {sizes.max() * 1e3:.4g} mm over the runs)"
               if sizes.max() > sizes.min() else "") + ".", "",
            "**Energy.** W_m,kin = v²/2 from the impact speed v"
            + ("" if angles == [0.0] else f" (the runs hit at {', '.join(f'{a:g}' for a in angles)} deg from the "
                                        "wall normal; the whole speed counts)") + ".", "",
            f"| v (m/s) | impacts k | W_m,kin (J/kg) | runs | broken | S | Wilson {LEVEL:.0%} interval | S fitted "
            "| bond damage (mean ± sd) | particle damage (mean ± sd) | largest fragment (mean ± sd) |",
            "|" + "---|" * 11]
    for lv in r.table:
        fitted = _fitted(r.fit, lv)
        text.append(f"| {lv.velocity:g} | {lv.impacts} | {lv.energy:.4g} | {lv.runs} | {lv.broken} | "
                    f"{lv.probability:.3g} | {lv.interval[0]:.3g} - {lv.interval[1]:.3g} | "
                    + (f"{fitted:.3g}" if math.isfinite(fitted) else "-") + " | "
                    + " | ".join(f"{m:.4g} ± {sd:.2g}" for m, sd in (lv.bond_damage, lv.particle_damage,
                                                                   lv.largest_fraction)) + " |")
    text += ["", "## Master curve", "",
             "S = 1 - exp(-f_mat x k (W_m,kin - W_m,min)) for W_m,kin > W_m,min, else 0 "
             f"({REFERENCE}).", ""]
    if r.fit is None:
        text += [f"**Not fitted:** {r.undetermined}.", ""]
    else:
        f = r.fit
        text += [f"Maximum likelihood on the {f.runs} binary outcomes ({f.broken} broken; Bernoulli with p = S of "
                 f"each run's W_m,kin, x and k); standard errors from the observed information (the inverse "
                 f"Hessian of the log-likelihood at the maximum); {f.level:.0%} intervals from the profile "
                 "likelihood.", "",
                 "| parameter | estimate ± standard error | "
                 f"{f.level:.0%} profile-likelihood interval |", "|---|---|---|",
                 f"| f_mat ({F_UNIT}) | {_pm(f.f_mat, f.se_f_mat)} | {_interval_text(f.f_mat_interval)} |",
                 f"| W_m,min ({W_UNIT}) | {_pm(f.w_min, f.se_w_min)} | {_interval_text(f.w_min_interval)} |",
                 "", f"Log-likelihood at the maximum: {f.log_likelihood:.6g}."
                 + (f" Correlation of the estimates: {f.covariance[0, 1] / (f.se_f_mat * f.se_w_min):.3f}."
                    if math.isfinite(f.se_f_mat) and math.isfinite(f.se_w_min) else ""), ""]
        text += [f"Note: {n}." for n in f.notes] + ([""] if f.notes else [])
    text += ["![breakage probability](breakage.png)", "",
             "All numbers per velocity: `breakage.csv` (threshold in its last column).", ""]
    path.write_text("\n".join(text))
    return path
