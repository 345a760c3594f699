# SPDX-License-Identifier: GPL-2.0-only
"""Setting scenario parameters by name: ``tbbm impact --set KEY=VALUE``, TOML scenario files
(``--scenario FILE.toml``) and ``ImpactScenario.with_overrides``.

A key is a field of :class:`~tbbm.scenarios.ImpactScenario` or of one of its sections, either
as a dotted path (``bonds.sigma_s``, ``particle.G``, ``wall.e``, ``pair.beam``,
``packing.porosity``; ``bond.`` is accepted for ``bonds.``) or flat where the field name is
unique (``sigma_s``, ``cov``, ``dt_fraction``, ``porosity``, ``beam``).  Two names stand for the
seeds: ``packing_seed`` (``packing.seed``, the packing) and ``strength_seed`` (``bonds.seed``,
the strength draw of create_tbbm_bonds); ``seed`` alone sets both.  Names shared by sections
(``G``, ``nu``, ``e``, ``mu_s``, ``mu_r``, ``E``) need their section.

Every error is a :class:`~tbbm.errors.UserError` of one line: an unknown key (with the closest
names), a value of the wrong type, or a value out of range (the dataclasses' own checks).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Any, Dict, Iterable, List, Mapping, Tuple

from .errors import UserError

#: section aliases accepted in dotted keys
SECTION_ALIASES = {"bond": "bonds"}
#: flat names that are not field names: name -> dotted paths it sets
ALIASES = {"packing_seed": ("packing.seed",), "strength_seed": ("bonds.seed",),
           "seed": ("packing.seed", "bonds.seed")}


def _sections(scenario) -> Dict[str, Any]:
    """Section name -> the dataclass instance of that section."""
    return {f.name: getattr(scenario, f.name) for f in dataclasses.fields(scenario)
            if dataclasses.is_dataclass(getattr(scenario, f.name))}


def _field_types(obj) -> Dict[str, str]:
    return {f.name: (f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type)))
            for f in dataclasses.fields(obj)}


def key_table(scenario) -> Tuple[Dict[str, Tuple[str, ...]], List[str]]:
    """(accepted key -> dotted paths it sets, the keys shared by several sections)."""
    top = {n: t for n, t in _field_types(scenario).items() if n not in _sections(scenario)}
    table: Dict[str, Tuple[str, ...]] = {n: (n,) for n in top}
    leaves: Dict[str, List[str]] = {}
    for sec, obj in _sections(scenario).items():
        for n in _field_types(obj):
            table[f"{sec}.{n}"] = (f"{sec}.{n}",)
            leaves.setdefault(n, []).append(f"{sec}.{n}")
    ambiguous = []
    for n, paths in leaves.items():
        if n in table:
            continue
        if len(paths) == 1:
            table[n] = (paths[0],)
        else:
            ambiguous.append(n)
    for n, paths in ALIASES.items():
        table[n] = paths
    ambiguous = [n for n in ambiguous if n not in table]
    return table, ambiguous


def _shared_paths(scenario, name: str) -> List[str]:
    return [f"{sec}.{name}" for sec, obj in _sections(scenario).items() if name in _field_types(obj)]


def resolve(scenario, key: str, source: str = "--set") -> Tuple[str, ...]:
    """The dotted paths `key` sets; a UserError naming the closest keys if it is not one."""
    key = key.strip()
    if "." in key:
        sec, _, rest = key.partition(".")
        key = f"{SECTION_ALIASES.get(sec, sec)}.{rest}"
    table, ambiguous = key_table(scenario)
    if key in table:
        return table[key]
    if key in ambiguous:
        raise UserError(f"{source}: {key} is in several sections; say which: {', '.join(_shared_paths(scenario, key))}")
    close = difflib.get_close_matches(key, list(table) + ambiguous, n=4, cutoff=0.6)
    if not close and "." in key:
        close = difflib.get_close_matches(key.rsplit(".", 1)[1], list(table), n=4, cutoff=0.6)
    hint = f"; closest: {', '.join(close)}" if close else "; `tbbm impact --list-params` lists them all"
    raise UserError(f"{source}: unknown parameter {key!r}{hint}")


_TRUE = {"yes", "true", "on", "1"}
_FALSE = {"no", "false", "off", "0"}


def convert(value: Any, type_name: str, key: str, source: str = "--set") -> Any:
    """`value` (a string from the command line, or a TOML value) as the field's type."""
    optional = "None" in type_name
    base = type_name.replace("| None", "").replace("None |", "").replace("Optional[", "").rstrip("]").strip()
    if optional and (value is None or (isinstance(value, str) and value.strip().lower() in ("none", ""))):
        return None
    what = {"float": "a number", "int": "an integer", "bool": "yes or no", "str": "a word"}.get(base, base)
    bad = UserError(f"{source}: {key} must be {what}" + (" (or none)" if optional else "") + f", got {value!r}")
    if base == "bool":
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in _TRUE | _FALSE:
            return value.strip().lower() in _TRUE
        raise bad
    if base == "str":
        if isinstance(value, str):
            return value.strip()
        raise bad
    if isinstance(value, bool):
        raise bad
    if base == "float":
        if isinstance(value, (int, float)):
            return float(value)
        try:
            return float(str(value).strip())
        except ValueError:
            raise bad from None
    if base == "int":
        if isinstance(value, int):
            return value
        try:
            f = float(str(value).strip()) if not isinstance(value, float) else value
        except ValueError:
            raise bad from None
        if not math.isfinite(f) or f != int(f):
            raise bad
        return int(f)
    return value


def parse_assignments(items: Iterable[str], source: str = "--set") -> Dict[str, str]:
    """``KEY=VALUE`` strings -> {KEY: VALUE} (later ones win)."""
    out: Dict[str, str] = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise UserError(f"{source}: expected KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def flatten(d: Mapping, prefix: str = "") -> Dict[str, Any]:
    """Nested mappings (a TOML document) -> {dotted key: value}."""
    out: Dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def read_toml(path) -> Dict[str, Any]:
    """A TOML scenario file as {dotted key: value}; unreadable or malformed: a UserError."""
    import tomllib  # noqa: PLC0415

    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise UserError(f"--scenario {path}: no such file") from None
    except OSError as exc:
        raise UserError(f"--scenario {path}: cannot read it ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"--scenario {path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise UserError(f"--scenario {path}: not a text file (TOML is UTF-8 text)") from None
    return flatten(doc)


def apply_overrides(scenario, overrides: Mapping[str, Any], source: "str | Mapping[str, str]" = "--set"):
    """A copy of `scenario` with `overrides` applied (see the module's notes).  All keys are
    resolved and converted first, then each section is rebuilt once (so its checks see all of
    its new values together).  `source` names where the values came from in messages: one name,
    or one per key (keys missing from it: "--set")."""
    def src(key: str) -> str:
        return source if isinstance(source, str) else source.get(key, "--set")

    sections = _sections(scenario)
    per: Dict[str, Dict[str, Any]] = {}
    origin: Dict[str, List[str]] = {}
    for key, value in overrides.items():
        for path in resolve(scenario, key, src(key)):
            sec, _, name = path.rpartition(".")
            obj = sections[sec] if sec else scenario
            per.setdefault(sec, {})[name] = convert(value, _field_types(obj)[name], key, src(key))
            if src(key) not in origin.setdefault(sec, []):
                origin[sec].append(src(key))
    new_sections = {}
    for sec, vals in per.items():
        try:
            if sec:
                new_sections[sec] = dataclasses.replace(sections[sec], **vals)
        except (TypeError, ValueError) as exc:
            raise UserError(f"{', '.join(origin[sec])}: {exc}") from None
    try:
        return dataclasses.replace(scenario, **per.get("", {}), **new_sections)
    except (TypeError, ValueError) as exc:
        raise UserError(f"{', '.join(origin.get('', [src('')]))}: {exc}") from None


def flat_values(scenario) -> Dict[str, Any]:
    """Every parameter of `scenario` as {dotted key: value} (the report's parameter table)."""
    return flatten(scenario.to_dict())


def describe_keys(scenario) -> List[str]:
    """One line per parameter: dotted key, flat name where there is one, default."""
    table, _ = key_table(scenario)
    flat_of = {paths[0]: k for k, paths in table.items() if "." not in k and len(paths) == 1 and "." in paths[0]}
    lines = []
    for path, value in flat_values(scenario).items():
        alias = flat_of.get(path)
        lines.append(f"{path:<28} {('(' + alias + ')') if alias else '':<22} {value!r}")
    lines.append("packing_seed = packing.seed, strength_seed = bonds.seed; seed sets both")
    return lines
