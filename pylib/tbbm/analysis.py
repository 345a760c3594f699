# SPDX-License-Identifier: GPL-2.0-only
"""Reading a run folder and the first analyses: thermo series, bond failures,
the final bond network and its fragments, per-frame damage.

Every file is read by the small readers here, each once per ``Run`` (the atom
dump in float64, every column at once); ``Run._universe`` still gives the atom
dump as an MDAnalysis Universe for those who want one.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .errors import UserError
from .layout import BOND_COLUMNS, BREAK_COLUMNS, ENERGY_TERMS, NVALUES  # noqa: F401  (BOND_COLUMNS: re-exported)

BOND_FILE_VERSION = 2    # write_tbbm_bonds layout: end rotations (docs/model.md §2b)
MODES = {1: "tension", 2: "shear", 3: "compression", 4: "flip"}


def _thermo_blocks(log: str | Path) -> list[tuple[list[str], list[list[float]]]]:
    """(columns, rows) of each thermo table of a LAMMPS log (one per run), in the log's order."""
    blocks: list[tuple[list[str], list[list[float]]]] = []
    cols: list[str] | None = None
    for line in Path(log).read_text(errors="replace").splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            cols = words
            blocks.append((cols, []))
            continue
        if cols is None:
            continue
        if line.startswith("Loop time"):
            cols = None
            continue
        try:
            vals = [float(w) for w in words]
        except ValueError:
            continue
        if len(vals) == len(cols):
            blocks[-1][1].append(vals)
    return blocks


def thermo(log: str | Path) -> dict[str, np.ndarray]:
    """All thermo rows of a LAMMPS log, column by column (runs concatenated; the columns of the
    first thermo header).  Where a later run starts at or before the last step so far (a run
    continued from a restart file, or the setup row of the next impact), its rows replace the
    earlier ones from that step on."""
    blocks = _thermo_blocks(log)
    rows: list[list[float]] = []
    for _, block in blocks:    # a run continued from a restart repeats steps: its rows replace the earlier ones
        if block:
            rows = [r for r in rows if r[0] < block[0][0]] + block
    if not rows:
        raise ValueError(f"thermo: no thermo rows in {log}")
    a = np.array(rows)
    return {name: a[:, k] for k, name in enumerate(blocks[0][0])}


#: the energy ledger's terms by what they are (names: ENERGY_TERMS); kinetic and elastic are the
#: state at the row, the others sums since the ledger's start (start_energy: a constant)
KINETIC = ("ke_trans", "ke_rot")
ELASTIC = ("bond_elastic", "contact_normal_elastic", "contact_tangential_elastic", "wall_normal_elastic",
           "wall_tangential_elastic")
DAMPING = ("damping_normal", "damping_tangential", "wall_damping_normal", "wall_damping_tangential")
FRICTION = ("sliding", "rolling", "wall_sliding", "wall_rolling")
WORK = ("work_gravity", "work_walls", "work_other")
CUMULATIVE = DAMPING + FRICTION + ("released_at_failure", "appeared_at_handover") + WORK + ("residual",)
_COLUMN = {name: k for k, name in enumerate(ENERGY_TERMS)}


@dataclass
class EnergyPartition:
    """Where the energy of an impact is at its end (J): what is left as kinetic and elastic
    energy, dissipated by damping and by friction (sliding and rolling), released by failing
    bonds; against what came in: the initial kinetic energy, the energy that appeared at
    hand-over and the external work.  The rest is the residual (integration error)."""

    initial_kinetic: float
    kinetic: float
    elastic: float
    damping: float
    friction: float
    released: float
    appeared: float
    work: float
    residual: float

    def percent(self) -> dict[str, float]:
        """Every field as % of the initial kinetic energy."""
        return {f: 100.0 * getattr(self, f) / self.initial_kinetic for f in self.__dataclass_fields__}

    def __add__(self, other: "EnergyPartition") -> "EnergyPartition":
        """The partition of two impacts together (each impact's energy counted once)."""
        return EnergyPartition(**{f: getattr(self, f) + getattr(other, f) for f in self.__dataclass_fields__})


@dataclass
class EnergyLedger:
    """compute tbbm/energy at each thermo row: `values[:, k]` is term k of ENERGY_TERMS (J),
    ``ledger["sliding"]`` a term by name.  The balance, at every row (to velocity Verlet's own
    term dt^2 |F|^2 / 8m, which the ledger leaves out: docs/energy.md):
    kinetic + elastic + damping + friction + released = start_energy + appeared + work + residual."""

    step: np.ndarray
    values: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[:, _COLUMN[name]]

    def __len__(self) -> int:
        return len(self.step)

    def sum(self, names: tuple[str, ...]) -> np.ndarray:
        return self.values[:, [_COLUMN[n] for n in names]].sum(axis=1)

    @property
    def initial_kinetic(self) -> float:
        return float(self.sum(KINETIC)[0])

    @property
    def closure(self) -> np.ndarray:
        """The residual over the start energy, at each row (the ledger's own check)."""
        return self["residual"] / self["start_energy"]

    def rows(self, keep: np.ndarray | slice) -> "EnergyLedger":
        """The rows `keep` selects (a mask or a slice)."""
        return EnergyLedger(self.step[keep], self.values[keep])

    def since(self, k: int) -> "EnergyLedger":
        """The ledger from row k on as if it had started there: the sums counted from row k, the
        start energy the kinetic and elastic energy of row k."""
        v = self.values[k:].copy()
        cum = [_COLUMN[n] for n in CUMULATIVE]
        v[:, cum] -= self.values[k, cum]
        v[:, _COLUMN["start_energy"]] = self.sum(KINETIC + ELASTIC)[k]
        return EnergyLedger(self.step[k:], v)

    def impacts(self) -> list["EnergyLedger"]:
        """One ledger per impact: a run relaunched between runs (ImpactScenario.impacts) has two
        rows at each relaunch step, the last of one impact and the first of the next.  Each later
        impact starts its own ledger there (`since`): the relaunch sets velocities and lifts the
        particles, energy that no term counts."""
        cuts = [0] + [int(k) + 1 for k in np.flatnonzero(self.step[1:] == self.step[:-1])] + [len(self)]
        parts = [self.rows(slice(a, b)) for a, b in zip(cuts, cuts[1:])]
        return parts[:1] + [p.since(0) for p in parts[1:]]

    def partition(self, k: int = -1) -> EnergyPartition:
        """The partition at row k (default: the last)."""
        return EnergyPartition(
            initial_kinetic=self.initial_kinetic, kinetic=float(self.sum(KINETIC)[k]),
            elastic=float(self.sum(ELASTIC)[k]), damping=float(self.sum(DAMPING)[k]),
            friction=float(self.sum(FRICTION)[k]), released=float(self["released_at_failure"][k]),
            appeared=float(self["appeared_at_handover"][k]), work=float(self.sum(WORK)[k]),
            residual=float(self["residual"][k]))


def energy_ledger(log: str | Path) -> EnergyLedger | None:
    """The energy ledger in a LAMMPS log's thermo output (columns ``c_energy[1]`` ...
    ``c_energy[22]``, as ImpactScenario renders them), None if it has none.  As in `thermo`, a run
    continued from a restart replaces the rows from its first step on; a run that starts at the
    last step so far (the next impact) keeps the row before it (see EnergyLedger.impacts)."""
    names = [f"c_energy[{k}]" for k in range(1, len(ENERGY_TERMS) + 1)]
    rows: list[list[float]] = []
    for cols, block in _thermo_blocks(log):
        if not block or names[-1] not in cols:
            continue
        take = [cols.index("Step")] + [cols.index(n) for n in names]
        if rows and block[0][0] < rows[-1][0]:
            rows = [r for r in rows if r[0] < block[0][0]]
        rows += [[r[k] for k in take] for r in block]
    if not rows:
        return None
    a = np.array(rows)
    return EnergyLedger(a[:, 0], a[:, 1:])


def dump_frames(path: str | Path) -> list[tuple[int, int]]:
    """(step, byte offset just past the frame) of every complete frame of a LAMMPS dump (atom or
    local): a frame counts once all its rows are written, newline included.  An interrupted or
    killed run can leave an incomplete last frame; this finds where the complete ones end."""
    out: list[tuple[int, int]] = []
    try:
        fh = open(path, "rb")
    except FileNotFoundError:
        return out
    with fh:
        while True:
            line = fh.readline()
            if not line:
                return out
            if not line.startswith(b"ITEM: TIMESTEP"):
                continue
            head = [fh.readline() for _ in range(8)]   # step, NUMBER, n, BOX, 3 bounds, ITEM: ATOMS/ENTRIES
            if not head[-1].endswith(b"\n") or not head[7].startswith(b"ITEM: "):
                return out
            try:
                step, n = int(head[0]), int(head[2])
            except ValueError:
                return out
            for _ in range(n):
                last = fh.readline()
                if not last.endswith(b"\n"):
                    return out
            out.append((step, fh.tell()))


def read_local_dump(path: str | Path) -> list[tuple[int, np.ndarray]]:
    """(step, rows) for every snapshot of a LAMMPS `dump local` (each snapshot parsed by numpy)."""
    out: list[tuple[int, np.ndarray]] = []
    lines = Path(path).read_text().splitlines()
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            start = k + 9    # TIMESTEP, value, NUMBER, n, BOX (4 lines), ENTRIES
            if n:
                a = np.array(" ".join(lines[start:start + n]).split(), dtype=float).reshape(n, -1)
            else:
                a = np.zeros((0, 0))
            out.append((step, a))
            k = start + n
        else:
            k += 1
    return out


def read_atom_dump(path: str | Path) -> list[tuple[int, list[str], np.ndarray]]:
    """(step, column names, rows) of every complete frame of a LAMMPS `dump custom` (float64)."""
    return parse_atom_frames(Path(path).read_text().splitlines())


def read_atom_frame(path: str | Path, step: int) -> tuple[list[str], np.ndarray] | None:
    """(column names, rows) of the frame of `step` of a `dump custom` (None if it has none),
    reading only that frame."""
    frames = dump_frames(path)
    for i, (s, end) in enumerate(frames):
        if s == step:
            with open(path, "rb") as fh:
                fh.seek(frames[i - 1][1] if i else 0)
                text = fh.read(end - (frames[i - 1][1] if i else 0)).decode()
            (_, cols, rows), = parse_atom_frames(text.splitlines())
            return cols, rows
    return None


def parse_atom_frames(lines: list[str]) -> list[tuple[int, list[str], np.ndarray]]:
    """The complete frames among the lines of a `dump custom`."""
    out: list[tuple[int, list[str], np.ndarray]] = []
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            if k + 8 >= len(lines):
                break
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            cols = lines[k + 8].split()[2:]
            start = k + 9
            if start + n > len(lines):
                break
            a = np.array(" ".join(lines[start:start + n]).split(), dtype=float).reshape(n, len(cols))
            out.append((step, cols, a))
            k = start + n
        else:
            k += 1
    return out


def breaks(path: str | Path) -> np.ndarray:
    """Every bond failure of a breaks dump as a structured array (fields BREAK_COLUMNS)."""
    parts = [a for _, a in read_local_dump(path) if len(a)]
    a = np.vstack(parts) if parts else np.zeros((0, len(BREAK_COLUMNS)))
    return np.rec.fromarrays(list(a.T), names=",".join(BREAK_COLUMNS))


def elevation_rose(n: np.ndarray, force: np.ndarray, bins: int = 9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bond force rose by elevation from the plane (the paper's angle, Fig 19): the angle of the
    bond axis above the horizontal plane, arcsin |n_z| in [0, pi/2] (a bond has no direction), in
    `bins` sectors of [0, pi/2]; returns (sector centres in rad, mean tensile force, mean
    compressive force magnitude) per sector (0 where none)."""
    elev = np.arcsin(np.clip(np.abs(n[:, 2]) / np.linalg.norm(n, axis=1), 0.0, 1.0))
    k = np.minimum((elev / (0.5 * np.pi) * bins).astype(int), bins - 1)
    cnt_t = np.bincount(k, weights=(force > 0).astype(float), minlength=bins)
    cnt_c = np.bincount(k, weights=(force < 0).astype(float), minlength=bins)
    mean_t = np.divide(np.bincount(k, weights=np.where(force > 0, force, 0.0), minlength=bins), cnt_t,
                       out=np.zeros(bins), where=cnt_t > 0)
    mean_c = np.divide(np.bincount(k, weights=np.where(force < 0, -force, 0.0), minlength=bins), cnt_c,
                       out=np.zeros(bins), where=cnt_c > 0)
    return (np.arange(bins) + 0.5) * 0.5 * np.pi / bins, mean_t, mean_c


def force_rose(n: np.ndarray, force: np.ndarray, bins: int = 18) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bond force rose in the vertical x-z plane (Fig 19): the axis angle atan2(n_z, n_x) folded
    to [0, pi) (a bond has no direction), `bins` sectors centred on k pi / bins (so the horizontal
    sector holds both 0 and pi); returns (sector centres in rad, mean tensile force, mean
    compressive force magnitude) per sector (0 where none)."""
    half = 0.5 * np.pi / bins
    phi = np.mod(np.arctan2(n[:, 2], n[:, 0]) + half, np.pi)
    k = np.minimum((phi / np.pi * bins).astype(int), bins - 1)
    tens = np.where(force > 0, force, 0.0)
    comp = np.where(force < 0, -force, 0.0)
    cnt_t = np.bincount(k, weights=(force > 0).astype(float), minlength=bins)
    cnt_c = np.bincount(k, weights=(force < 0).astype(float), minlength=bins)
    mean_t = np.divide(np.bincount(k, weights=tens, minlength=bins), cnt_t, out=np.zeros(bins), where=cnt_t > 0)
    mean_c = np.divide(np.bincount(k, weights=comp, minlength=bins), cnt_c, out=np.zeros(bins), where=cnt_c > 0)
    return np.arange(bins) * np.pi / bins, mean_t, mean_c


@dataclass
class FractureZone:
    """The damaged region (particles with damage >= threshold; the paper shows those below 0.1
    faded), described as a cone standing on the plane z = 0 (Fig 12)."""

    count: int
    mean_damage: float
    height: float          # top of the zone above the plane (98th percentile of z), m
    base_radius: float     # horizontal reach of its lowest layer from its axis (95th percentile), m
    half_angle: float      # atan(base_radius / height), degrees

    @classmethod
    def of(cls, x: np.ndarray, damage: np.ndarray, threshold: float = 0.1, layer: float | None = None
           ) -> "FractureZone":
        sel = damage >= threshold
        if not sel.any():
            return cls(0, 0.0, 0.0, 0.0, 0.0)
        p, d = x[sel], damage[sel]
        # percentiles, not extremes: scattered debris (fully damaged, flying off) must not set them
        axis = np.median(p[:, :2], axis=0)
        height = float(np.percentile(p[:, 2], 98))
        layer = layer if layer is not None else 0.1 * height
        base = p[p[:, 2] <= p[:, 2].min() + layer]
        base_radius = float(np.percentile(np.linalg.norm(base[:, :2] - axis, axis=1), 95))
        angle = float(np.degrees(np.arctan2(base_radius, height))) if height > 0 else 90.0
        return cls(int(sel.sum()), float(d.mean()), height, base_radius, angle)


@dataclass
class BondTable:
    """The bond state of a `write_tbbm_bonds` file (one row per bond ever made)."""

    id_a: np.ndarray
    id_b: np.ndarray
    state: np.ndarray     # 0 intact, 1 tension, 2 shear, 3 compression, 4 flip
    values: np.ndarray    # (n, NVALUES): the tbbm::slot values (tbbm.layout.SLOT)

    @property
    def intact(self) -> np.ndarray:
        return self.state == 0


def read_bonds(path: str | Path) -> BondTable:
    rows: list[list[float]] = []
    section = None
    version = None
    for line in Path(path).read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        words = line.split()
        if words[0] == "version":
            version = int(words[1])
            if version != BOND_FILE_VERSION:
                raise ValueError(f"{path}: bond file version {version}, this tbbm reads {BOND_FILE_VERSION}")
            continue
        if words[0] == "law":    # (the values' layout: the bond law's, tbbm.layout)
            continue
        if words[0] in ("bonds", "contacts"):
            if version is None:
                raise ValueError(f"{path}: no 'version' line: written by tbbm 0.1 before the energy-consistent "
                                 "bond law (end moments, not end rotations); rerun the case to regenerate it")
            section = words[0]
            continue
        if section == "bonds":
            rows.append([float(w) for w in words])
    a = np.array(rows).reshape(len(rows), -1) if rows else np.zeros((0, 28))
    return BondTable(a[:, 0].astype(np.int64), a[:, 1].astype(np.int64), a[:, 2].astype(int), a[:, 3:])


@dataclass
class Fragments:
    """Connected components of the intact-bond network."""

    labels: np.ndarray          # fragment index of each atom (ordered like `ids`)
    masses: np.ndarray          # fragment masses, largest first
    total_mass: float

    @property
    def count(self) -> int:
        return len(self.masses)

    @property
    def largest_fraction(self) -> float:
        """Mass fraction of the largest survived cluster."""
        return float(self.masses[0] / self.total_mass)

    def t10(self) -> float:
        """Mass fraction of fragments smaller than 1/10 of the parent's size: equivalent
        diameter below 1/10 of the whole, i.e. mass below 1/1000 of the total."""
        return float(self.masses[self.masses < 1e-3 * self.total_mass].sum() / self.total_mass)


def fragments(ids: np.ndarray, masses: np.ndarray, id_a: np.ndarray, id_b: np.ndarray) -> Fragments:
    """Fragments joined by the bonds (id_a, id_b) (pass only the intact ones)."""
    ids = np.asarray(ids)
    index = {int(t): k for k, t in enumerate(ids)}
    i = np.array([index[int(t)] for t in id_a], dtype=np.int64)
    j = np.array([index[int(t)] for t in id_b], dtype=np.int64)
    n = len(ids)
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    ncomp, labels = connected_components(graph, directed=False)
    mass = np.bincount(labels, weights=np.asarray(masses, dtype=float), minlength=ncomp)
    return Fragments(labels=labels, masses=np.sort(mass)[::-1], total_mass=float(np.sum(masses)))


def killed_run_status(path: Path) -> dict:
    """The status of a run folder without status.json (its run was killed): unfinished, with its
    last complete frame."""
    from .run import last_complete_frame  # noqa: PLC0415

    from .scene import scene_from_params  # noqa: PLC0415

    params = json.loads((path / "params.json").read_text())
    t0 = scene_from_params(params).time_origin()
    frame, sizes = last_complete_frame(path, float(params["timestep"]), t0)
    return {"finished": False, "interrupted": True, "killed": True, "last_frame": frame, "dump_bytes": sizes}


@dataclass
class Run:
    """A run folder: a finished run, or with ``open(..., partial=True)`` the finished part of an
    interrupted one (everything read stops at its last complete frame, ``last_frame_step``)."""

    path: Path
    params: dict
    status: dict = field(default_factory=lambda: {"finished": True})
    _tmp: object = field(default=None, repr=False, compare=False)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def _cached(self, key: str, make):
        """Each file is read once per Run: the result of `make()` is kept under `key`."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    @classmethod
    def open(cls, path: str | Path, partial: bool = False) -> "Run":
        """Open a finished run.  With `partial`, also an unfinished one that recorded a last
        complete frame (an interrupted run); anything else is refused with a UserError."""
        path = Path(path)
        if not path.exists():
            raise UserError(f"{path}: no such folder")
        if not path.is_dir():
            raise UserError(f"{path} is not a folder (give a run folder of tbbm impact, crush, ...)")
        status_file = path / "status.json"
        if not status_file.exists() and partial and (path / "params.json").exists() and (path / "atoms.dump").exists():
            # killed before it could write its status (SIGKILL, out of time): what it left, as tbbm
            # continue sees it
            status = killed_run_status(path)
        elif not status_file.exists():
            raise UserError(f"{path} is not a finished run: no status.json (not a tbbm run folder, or the run "
                            "is still going)")
        else:
            try:
                status = json.loads(status_file.read_text())
            except ValueError as exc:
                raise UserError(f"{status_file}: not readable ({exc})") from None
        if not status.get("finished"):
            frame = status.get("last_frame")
            why = ("interrupted" if status.get("interrupted") else "it failed") + \
                (f", last complete frame at step {frame['step']}" if frame else ", no complete frame")
            if not partial or not frame:
                raise UserError(f"{path} is not a finished run ({why})")
            if frame["frames"] < 2:
                raise UserError(f"{path} is not a finished run ({why}: nothing after the start to report)")
        # the files as the run left them (runs that recorded their sizes): a shorter file was cut
        recorded = {**status.get("dump_bytes", {}), **({"log.lammps": status["log_bytes"]} if "log_bytes" in status else {})}
        for name, size in recorded.items():
            now = (path / name).stat().st_size if (path / name).exists() else 0
            if now < size:
                raise UserError(f"{path}/{name} is shorter than the run left it ({now} of {size} bytes): the folder "
                                "was cut or edited since; rerun it (or copy the file back)")
        return cls(path, json.loads((path / "params.json").read_text()), status)

    @property
    def partial(self) -> bool:
        """An interrupted run opened for its finished part."""
        return not self.status.get("finished", True)

    @property
    def last_frame_step(self) -> float:
        """The last step read (the last complete frame of a partial run; no limit otherwise)."""
        return float(self.status["last_frame"]["step"]) if self.partial else float("inf")

    def describe_partial(self) -> str:
        """One line on what a partial run holds ("" for a finished run)."""
        if not self.partial:
            return ""
        s, frame = self.status, self.status["last_frame"]
        reached = s.get("last_step", frame["step"])
        how = ("killed without a status.json (or still running)" if s.get("killed") and "last_step" not in s
               else "interrupted" if s.get("interrupted") else "failed")
        return (f"partial: {how} at step {reached} of {self.scene.total_steps(self.dt)} "
                f"(t = {(reached * self.dt - self.t0) * 1e3:.4f} ms after first contact); numbers and figures "
                f"up to its last complete frame, step {frame['step']} (t = {frame['time'] * 1e3:.4f} ms)")

    def _file(self, name: str) -> Path:
        """The file to read: for a partial run whose dump ends in an incomplete frame, a copy
        holding only its complete frames."""
        path = self.path / name
        limit = self.status.get("dump_bytes", {}).get(name) if self.partial else None
        if limit is None or not path.exists() or path.stat().st_size <= limit:
            return path
        if self._tmp is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="tbbm-partial-")
        copy = Path(self._tmp.name) / name
        if not copy.exists():
            with open(path, "rb") as src, open(copy, "wb") as dst:
                shutil.copyfileobj(src, dst)
                dst.truncate(limit)
        return copy

    @property
    def dt(self) -> float:
        return float(self.params["timestep"])

    @property
    def scene(self):
        """The scene that made the run (tbbm.scene), rebuilt from params.json."""
        from .scene import scene_from_params  # noqa: PLC0415

        return self._cached("scene", lambda: scene_from_params(self.params))

    @property
    def t0(self) -> float:
        """The scene's time zero (first contact), in seconds after the start."""
        return self.scene.time_origin()

    def column(self, meaning: str) -> np.ndarray:
        """A thermo column by what it means (the scene's THERMO: "kinetic", "intact", ...)."""
        return self.thermo()[self.scene.THERMO[meaning]]

    def time(self) -> np.ndarray:
        """Simulated seconds after the scene's time zero of each thermo row."""
        return self.thermo()["Step"] * self.dt - self.t0

    def thermo(self) -> dict[str, np.ndarray]:
        return self._cached("thermo", self._thermo)

    def _thermo(self) -> dict[str, np.ndarray]:
        th = thermo(self.path / "log.lammps")
        if self.partial:
            keep = th["Step"] <= self.last_frame_step
            th = {k: v[keep] for k, v in th.items()}
        return th

    def energy(self) -> list[EnergyLedger]:
        """The energy ledger of each impact (EnergyLedger.impacts), up to the last complete frame
        of a partial run; [] for a run without one (``energy`` off, or made before the ledger)."""
        return self._cached("energy", self._energy)

    def _energy(self) -> list[EnergyLedger]:
        led = energy_ledger(self.path / "log.lammps")
        if led is None:
            return []
        if self.partial:
            led = led.rows(led.step <= self.last_frame_step)
        if self.params["scenario"]["impacts"] == 1:    # a continuation from the last row repeats it
            led = led.rows(np.append(led.step[1:] != led.step[:-1], True))
        return led.impacts()

    def breaks(self) -> np.ndarray:
        return self._cached("breaks", self._breaks)

    def _breaks(self) -> np.ndarray:
        b = breaks(self._file("breaks.dump"))
        return b[b.step <= self.last_frame_step] if self.partial else b

    def bond_snapshots(self) -> list[tuple[float, np.ndarray]]:
        """(time after contact, rows with BOND_COLUMNS) of each per-bond dump."""
        return [(step * self.dt - self.t0, a) for step, a in self._bond_dump() if step <= self.last_frame_step]

    def _bond_dump(self) -> list[tuple[int, np.ndarray]]:
        return self._cached("bonds.dump", lambda: read_local_dump(self._file("bonds.dump")))

    def final_bonds(self) -> BondTable:
        """The bond state at the end: `final.bonds`; for a partial run the state at its last
        complete frame (the bonds of final.bonds, or of the first per-bond dump if LAMMPS did not
        get to write it, broken as the break records up to that frame say)."""
        return self._cached("final_bonds", self._final_bonds)

    def _final_bonds(self) -> BondTable:
        if not self.partial:
            return read_bonds(self.path / "final.bonds")
        table = None
        if self.status.get("input_completed") and (self.path / "final.bonds").exists():
            table = read_bonds(self.path / "final.bonds")
        else:
            snaps = self._bond_dump()
            if not snaps or snaps[0][1].size == 0:
                raise UserError(f"{self.path}: neither final.bonds nor a per-bond dump to read the bonds from")
            a = snaps[0][1]
            table = BondTable(a[:, 0].astype(np.int64), a[:, 1].astype(np.int64), np.zeros(len(a), int),
                              np.full((len(a), NVALUES), np.nan))
        b = self.breaks()
        mode = {(min(int(i), int(j)), max(int(i), int(j))): int(m) for i, j, m in zip(b.id_a, b.id_b, b.mode)}
        state = np.array([mode.get((min(int(i), int(j)), max(int(i), int(j))), 0)
                          for i, j in zip(table.id_a, table.id_b)], dtype=int)
        return BondTable(table.id_a, table.id_b, state, table.values)

    def data(self):
        """The run's data file (tbbm.lammps_data.read_data), read once."""
        from . import lammps_data  # noqa: PLC0415

        return self._cached("data", lambda: lammps_data.read_data(self.path / "agglomerate.data"))

    def fragments(self) -> Fragments:
        def make():
            data = self.data()
            b = self.final_bonds()
            return fragments(data.ids, data.masses, b.id_a[b.intact], b.id_b[b.intact])

        return self._cached("fragments", make)

    def _box_lows(self) -> list[np.ndarray]:
        """Lower box bounds of each atom-dump frame (MDAnalysis shifts positions by them, and a
        shrink-wrapped box moves from frame to frame)."""
        lows = []
        with open(self._file("atoms.dump")) as fh:
            for line in fh:
                if line.startswith("ITEM: BOX BOUNDS"):
                    lows.append(np.array([float(next(fh).split()[0]) for _ in range(3)]))
        return lows

    def frames(self, columns: tuple[str, ...] = ("damage",)):
        """Yield (time after first contact, positions, {column: values}) for each atom-dump frame
        (float64, in the simulation's coordinates).  The dump is read once per Run, every column
        at once."""
        for t, x, c in self._all_frames():
            yield t, x, {k: c[k] for k in columns}

    def dump_columns(self) -> list[str]:
        """The per-atom columns of the atom dump besides id, type and x y z."""
        with open(self._file("atoms.dump")) as fh:
            for line in fh:
                if line.startswith("ITEM: ATOMS"):
                    return [c for c in line.split()[2:] if c not in ("id", "type", "x", "y", "z")]
        return []

    def _all_frames(self) -> list:
        def make():
            out = []
            for step, cols, a in read_atom_dump(self._file("atoms.dump")):
                if step > self.last_frame_step:
                    break
                c = {name: a[:, k] for k, name in enumerate(cols)}
                x = np.column_stack([c["x"], c["y"], c["z"]])
                out.append((step * self.dt - self.t0, x,
                            {name: v for name, v in c.items() if name not in ("id", "type", "x", "y", "z")}))
            return out

        return self._cached("frames", make)

    def _universe(self, columns):
        """The atom dump as an MDAnalysis Universe with `columns` as extra per-atom data."""
        import warnings  # noqa: PLC0415

        import MDAnalysis as mda  # noqa: PLC0415

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)    # masses are not in the dump
            return mda.Universe(str(self._file("atoms.dump")), format="LAMMPSDUMP",
                                additional_columns=list(columns), dt=1.0)

    def series(self) -> dict[str, np.ndarray]:
        return self._cached("series", self._series)

    def _series(self) -> dict[str, np.ndarray]:
        """Per atom-dump frame (Fig 13): time after contact, mean damage ratio, mean vertical
        velocity, mean horizontal speed, centre-of-mass height (mass-weighted), and the
        agglomerate's displacement since the first frame (for Fig 14)."""
        out: dict[str, list[float]] = {k: [] for k in ("t", "damage", "vz", "vh", "z_com")}
        for t, x, c in self.frames(("radius", "damage", "vx", "vy", "vz")):
            m = c["radius"] ** 3    # equal density: mass ~ r^3
            out["t"].append(t)
            out["damage"].append(float(np.mean(c["damage"])))
            out["vz"].append(float(np.average(c["vz"], weights=m)))
            out["vh"].append(float(np.average(np.hypot(c["vx"], c["vy"]), weights=m)))
            out["z_com"].append(float(np.average(x[:, 2], weights=m)))
        res = {k: np.array(v) for k, v in out.items()}
        res["displacement"] = res["z_com"][0] - res["z_com"]
        return res

    def fracture_zone(self, threshold: float = 0.1, initial: bool = True) -> FractureZone:
        """The fracture zone of the last atom-dump frame's damage, measured in the initial
        coordinates (the first frame, where the damaged region is a cone standing on the plane,
        Fig 12), or with `initial` False on the deformed positions of the last frame."""
        frames = self._all_frames()
        x = frames[0][1] if initial else frames[-1][1]
        return FractureZone.of(x, frames[-1][2]["damage"], threshold)

    def damage(self) -> tuple[np.ndarray, np.ndarray]:
        """(time after first contact, mean particle damage ratio) per atom-dump frame."""
        frames = self._all_frames()
        return (np.array([f[0] for f in frames]), np.array([float(np.mean(f[2]["damage"])) for f in frames]))
