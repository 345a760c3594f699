# SPDX-License-Identifier: GPL-2.0-only
"""The scene protocol: what every scenario declares, so that running, continuing, analysing,
reporting, sweeping and validating never need to know which scene made a run folder.

A scene is a dataclass of parameters (with their ranges, checked in ``__post_init__``) that
subclasses :class:`Scene` and declares

* ``name`` (its CLI subcommand, and what ``params.json`` records), ``title`` and ``input_file``;
* ``QUICK``: what ``--quick`` changes, and ``flags``: its own command-line flags;
* ``THERMO``: its thermo columns, meaning -> LAMMPS expression (read with :meth:`Run.column`);
* ``place`` / ``box``: where the packing goes; ``render`` (and ``render_continue``): the input;
* ``time_origin``: simulated seconds from the start to its time zero (first contact);
* ``steps`` / ``total_steps``: how long it runs (at most, for a scene that stops on an outcome);
* ``headline``, ``numbers`` and ``figures``: its outcome, for ``tbbm analyze`` and reports.

``register`` makes a scene known to the CLI and to :func:`scene_from_params`, which rebuilds the
scene of a run folder.  A new scene is one class with ``@register`` in a module named in
``BUILTIN`` (docs/scenes.md).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Dict, List, Mapping, Tuple, Type

import numpy as np

if TYPE_CHECKING:    # (no runtime import: analysis and report import the scenes)
    from .analysis import Run
    from .packing import Packing, PackingParams

#: the unit of each parameter, by its name (the last part of its dotted key); "-": none
PARAMETER_UNITS = {
    "velocity": "m/s", "speed": "m/s", "angle": "deg", "spin": "rad/s", "duration": "s", "gap": "m",
    "density": "kg/m^3", "gravity": "m/s^2", "G": "Pa", "E": "Pa", "nu": "-", "e": "-", "mu_s": "-", "mu_r": "-",
    "lam": "-", "sigma_c": "Pa", "sigma_t": "Pa", "sigma_s": "Pa", "cov": "-", "multiplier": "-", "seed": "-",
    "dt_fraction": "of the critical step", "dump_every": "s", "bond_dump_every": "s", "thermo_every": "steps",
    "restart_every": "s", "impacts": "-", "max_strain": "of the height", "drop": "of the peak force",
    "check_every": "strain", "shear_factor": "-", "guard_every": "steps", "n_particles": "-", "porosity": "-",
    "mould_diameter": "m", "mould_height": "m", "mould_lx": "m", "mould_ly": "m", "mould_lz": "m", "d_mean": "m",
    "d_sd": "m", "d_min": "m", "d_max": "m", "max_overlap": "d_mean", "target_overlap": "d_mean",
    "insert_solid_fraction": "-", "growth_steps": "-", "stage_iterations": "-", "max_iterations": "-",
}

#: thermo_style keywords whose log column header differs (THERMO holds the headers)
THERMO_KEYWORDS = {"KinEng": "ke", "PotEng": "pe", "TotEng": "etotal", "Temp": "temp", "Press": "press"}


def thermo_keywords(headers) -> str:
    """The thermo_style custom arguments of the log column `headers`."""
    return " ".join(THERMO_KEYWORDS.get(h, h) for h in headers)


#: every registered scene, by name
SCENES: Dict[str, Type["Scene"]] = {}


def register(cls: Type["Scene"]) -> Type["Scene"]:
    """Class decorator: make `cls` a scene of the CLI (``tbbm <name>``) and of run folders."""
    if not cls.name or cls.name in SCENES and SCENES[cls.name] is not cls:
        raise ValueError(f"scene {cls.__name__}: needs a name of its own, got {cls.name!r}")
    SCENES[cls.name] = cls
    return cls


#: the modules of tbbm that hold scenes (importing one registers its scenes)
BUILTIN = ("scenarios", "crush")


def scene_class(name: str) -> Type["Scene"]:
    import importlib  # noqa: PLC0415

    for module in BUILTIN:
        importlib.import_module(f"{__package__}.{module}")
    try:
        return SCENES[name]
    except KeyError:
        raise ValueError(f"unknown scene {name!r}; known: {', '.join(sorted(SCENES))}") from None


def build(cls: type, values: Mapping[str, Any]):
    """An instance of the dataclass `cls` from a nested dict (as ``dataclasses.asdict`` writes
    it): each field whose type is a dataclass is built from its sub-dict."""
    hints = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for k, v in values.items():
        if k not in hints:
            raise ValueError(f"{cls.__name__}: no parameter {k!r} (a run folder of another version?)")
        default = hints[k].default_factory() if hints[k].default_factory is not dataclasses.MISSING else None
        kwargs[k] = build(type(default), v) if dataclasses.is_dataclass(default) and isinstance(v, Mapping) else v
    return cls(**kwargs)


def scene_from_params(params: Mapping[str, Any]) -> "Scene":
    """The scene of a run folder's params.json (folders without a ``scene`` are impacts)."""
    return build(scene_class(params.get("scene", "impact")), params["scenario"])


class Scene:
    """Base of the scenes (see the module).  Subclasses are dataclasses with at least the fields
    ``density``, ``particle``, ``bonds``, ``dt_fraction``, ``dump_every``, ``restart_every``,
    ``thermo_every``, ``dumps``, ``energy``, ``pair`` and ``packing``."""

    name: ClassVar[str] = ""
    title: ClassVar[str] = ""
    #: the command's one-line help and the text after its options (tbbm <name> --help)
    summary: ClassVar[str] = ""
    epilog: ClassVar[str] = ""
    input_file: ClassVar[str] = "in.lammps"
    #: what --quick sets (keys as --set)
    QUICK: ClassVar[Dict[str, Any]] = {}
    #: its own flags: (flag, key, type, help) -> --flag VALUE sets key
    flags: ClassVar[Tuple[Tuple[str, str, type, str], ...]] = ()
    #: the flags that set how long it runs (named when a run is over the step budget)
    length_flags: ClassVar[Tuple[str, ...]] = ()
    #: thermo columns: meaning -> LAMMPS expression as it heads the log's column
    THERMO: ClassVar[Dict[str, str]] = {}
    #: what each key of `numbers` is (a sweep's comparison), and those its table and figure show
    NUMBERS: ClassVar[Dict[str, str]] = {}
    SHOWN: ClassVar[Tuple[str, ...]] = ()
    #: the THERMO column of the force a sweep overlays, and its axis label
    main_force: ClassVar[Tuple[str, str]] = ("", "")
    #: whether a run may end before total_steps on its own (an outcome reached): finished then
    #: means that its input completed
    stops_on_outcome: ClassVar[bool] = False

    # --- parameters -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def with_overrides(self, overrides, source="--set"):
        """A copy with `overrides` ({key: value}, keys as ``--set``: field names, flat where
        unique, or dotted paths such as ``bonds.sigma_s``) applied; a ``UserError`` (one line)
        for an unknown key, a bad value or a value out of range."""
        from .overrides import apply_overrides  # noqa: PLC0415

        return apply_overrides(self, overrides, source)

    @classmethod
    def from_toml(cls, path, base=None):
        """The scene of a TOML file (keys as `with_overrides`; tables for sections) applied to
        `base` (default: the scene's defaults)."""
        from .overrides import read_toml  # noqa: PLC0415

        return (base or cls()).with_overrides(read_toml(path), source=str(path))

    @property
    def packing_seed(self) -> int:
        return self.packing.seed

    @property
    def strength_seed(self) -> int:
        return self.bonds.seed

    # --- time -----------------------------------------------------------------------------
    def timestep(self, packing: "Packing") -> float:
        from .scenarios import critical_step  # noqa: PLC0415

        return self.dt_fraction * critical_step(packing, self.density, self.particle, self.bonds)

    def max_timestep(self, packing_params: "PackingParams") -> float:
        """An upper bound of `timestep` before packing: `dt_fraction` of the Rayleigh step of the
        largest sphere the size distribution allows (d_max / 2)."""
        from .scenarios import rayleigh_step  # noqa: PLC0415

        return self.dt_fraction * rayleigh_step(0.5 * packing_params.d_max, self.density, self.particle)

    def simulated_time(self) -> float:
        """Simulated seconds of the whole run (at most)."""
        raise NotImplementedError

    def min_total_steps(self, packing_params: "PackingParams") -> int:
        """A lower bound of `total_steps` before packing (from `max_timestep`)."""
        return int(self.simulated_time() / self.max_timestep(packing_params))

    def dump_steps(self, dt: float) -> int:
        return max(1, int(round(self.dump_every / dt)))

    def restart_steps(self, dt: float) -> int:
        """Steps between restart files: `restart_every` rounded to whole atom-dump intervals (0: none)."""
        if self.restart_every <= 0:
            return 0
        k = self.dump_steps(dt)
        return max(1, int(round(self.restart_every / (k * dt)))) * k

    def steps(self, dt: float) -> int:
        raise NotImplementedError

    def total_steps(self, dt: float) -> int:
        return self.steps(dt)

    def time_origin(self) -> float:
        """Simulated seconds from the start of the run to the scene's time zero."""
        raise NotImplementedError

    # --- input ----------------------------------------------------------------------------
    def place(self, packing: "Packing") -> np.ndarray:
        raise NotImplementedError

    def box(self, x: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """The simulation box (3 x 2: lo, hi) of the placed agglomerate: 1 mm beyond it."""
        lo = x.min(axis=0) - radii.max() - 1e-3
        hi = x.max(axis=0) + radii.max() + 1e-3
        return np.column_stack([lo, hi])

    def render_extra(self, x: np.ndarray, radii: np.ndarray) -> Dict[str, Any]:
        """Keywords of `render` that come from the placed agglomerate (positions `x`)."""
        return {}

    def render(self, data_file: str, dt: float, steps: int | None = None, **placed) -> str:
        raise NotImplementedError

    def render_continue(self, restart_file: str, dt: float, step: int) -> str:
        raise ValueError(f"a {self.name} run cannot be continued from a restart file; run it again")

    # --- outcome --------------------------------------------------------------------------
    def headline(self, run: "Run") -> List[Tuple[str, str]]:
        """(label, value with unit) rows: what ``tbbm analyze`` prints and a report leads with."""
        raise NotImplementedError

    def numbers(self, run: "Run") -> Dict[str, float]:
        """The outcome as plain numbers (analysis.json's ``numbers``, a sweep's comparison)."""
        raise NotImplementedError

    def figures(self, run: "Run", outdir: Path, options: Mapping[str, Any]) -> Dict[str, Path]:
        """The report's figures, the main one first (`options`: the report command's, e.g.
        ``rose_time``)."""
        raise NotImplementedError

    def report_sections(self, run: "Run", figs: Dict[str, Path], options: Mapping[str, Any]) -> List[str]:
        """Markdown lines of the report after the headline and the main figure, before the
        parameters: by default the other figures."""
        return [f"![{name}]({p.name})" for name, p in list(figs.items())[1:]] + [""]
