"""The parameter sets shipped with tcsim: vehicles, tracks, wheel-rail contact and solver settings.

Each set is package data, tcsim/params/<group>/<name>.yaml (group vehicle,
track, contact or solver), one key per field of the group's dataclass
(VehicleParams, TrackParams, ContactParams, SolverParams), every value with
its unit and source in the file's comments. tcsim reads them without Hydra;
the project's Hydra tree (conf/config.yaml) selects the same files through
its search path (pkg://tcsim.params), so `vehicle=cooperrider` on a command
line and `load_system("cooperrider")` here give the same parameters.

A file may start from other sets of its own group with a Hydra defaults list
(`defaults: [hsfv1, _self_]`: hsfv1's values, then the file's own on top,
merged key by key). A vehicle set may also name the set of another group it
needs, with Hydra's override entry (`- override /solver@_global_.solver: ros34pw2_stiff`
in tcsim/params/vehicle/cooperrider.yaml): selecting the vehicle selects that
set where none is named (`selected_sets`; on the command line a `solver=...`
or `solver.<key>=...` still wins). No other Hydra feature is used in these files.

Example::

    import tcsim

    system = tcsim.load_system("hsfv1")              # vehicle hsfv1, the default track, contact and solver
    bogie = tcsim.load_system("cooperrider")         # with the solver set it names (ros34pw2_stiff)
    loose = tcsim.load_system("cooperrider", solver="default")   # a solver named explicitly wins
    tcsim.parameter_sets("vehicle")                  # the names of the shipped vehicles
"""
from __future__ import annotations

import copy
import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

from .contact import ContactParams, contact_table
from .system import SolverParams, System
from .vehicle import TrackParams, VehicleParams

__all__ = ["PARAMS_DIR", "GROUPS", "DEFAULTS", "parameter_sets", "parameter_set", "build", "load_params",
           "load_system", "read_yaml", "selected_sets"]

#: the folder of the parameter sets (package data, a package itself: Hydra's pkg://tcsim.params)
PARAMS_DIR = Path(__file__).resolve().parent / "params"
#: group -> the dataclass its files fill
GROUPS = {"vehicle": VehicleParams, "track": TrackParams, "contact": ContactParams, "solver": SolverParams}
#: group -> the set used when none is named (the same as conf/config.yaml's defaults list; a test checks it)
DEFAULTS = {"vehicle": "hsfv1", "track": "flexible", "contact": "s1002_uic60", "solver": "default"}

T = TypeVar("T")


class _Loader(yaml.SafeLoader):
    """YAML 1.1 safe loading, with the numbers read as YAML 1.2 and OmegaConf read them: 8.0e7, 1e-5 and
    2.5e-6 are floats (YAML 1.1 wants a dot and a signed exponent), and no timestamps."""


_FLOAT = re.compile(r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                        |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
                        |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X)
_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag not in ("tag:yaml.org,2002:float", "tag:yaml.org,2002:timestamp")]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def read_yaml(path: str | Path) -> Any:
    """A YAML file as plain data (safe loading), its numbers read as OmegaConf reads them (8.0e7 and 1e-5
    are floats, not strings)."""
    return yaml.load(Path(path).read_text(), Loader=_Loader)


def _check_group(group: str) -> None:
    if group not in GROUPS:
        raise ValueError(f"unknown parameter group {group!r}; allowed: {sorted(GROUPS)}")


def parameter_sets(group: str) -> list[str]:
    """The names of the shipped sets of `group` (vehicle, track, contact, solver), sorted."""
    _check_group(group)
    return sorted(p.stem for p in (PARAMS_DIR / group).glob("*.yaml"))


def _merge(base: dict, over: dict) -> dict:
    """`over` merged into a copy of `base`, key by key (mappings recursively, everything else replaced)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def _read_set(group: str, name: str, _seen: tuple) -> Any:
    """The raw YAML of the set `name` of `group` (checked: a shipped set, no loop in the defaults lists)."""
    _check_group(group)
    path = PARAMS_DIR / group / f"{name}.yaml"
    if not isinstance(name, str) or not path.is_file():
        raise ValueError(f"no {group} parameter set {name!r}; allowed: {parameter_sets(group)}")
    if name in _seen:
        raise ValueError(f"{group}/{name}.yaml: its defaults list loops ({' -> '.join(_seen + (name,))})")
    return read_yaml(path) or {}


def load_params(group: str, name: str, _seen: tuple = ()) -> dict:
    """The set `name` of `group` as a plain mapping: its file with its defaults list applied."""
    raw = _read_set(group, name, _seen)
    if not isinstance(raw, dict):
        raise ValueError(f"{group}/{name}.yaml must hold a mapping; got {type(raw).__name__}")
    if "${" in repr(raw):
        raise ValueError(f"{group}/{name}.yaml: interpolations (${{...}}) are not supported in parameter sets")
    defaults = raw.pop("defaults", ["_self_"])
    if "_self_" not in defaults:
        defaults = list(defaults) + ["_self_"]
    out: dict = {}
    for entry in defaults:
        if entry == "_self_":
            out = _merge(out, raw)
        elif isinstance(entry, str):
            out = _merge(out, load_params(group, entry, _seen + (name,)))
        elif _other_group(group, name, entry) is None:
            raise ValueError(f"{group}/{name}.yaml: a defaults entry must name a set of the same group, be "
                             f"_self_ or (a vehicle set) select another group's set as `override /<group>@_global_."
                             f"<group>: <set>`; got {entry!r}")
    return out


_OVERRIDE = re.compile(r"^override /(\w+)@_global_\.(\w+)$")


def _other_group(group: str, name: str, entry: Any) -> tuple[str, str] | None:
    """(other group, its set) of a defaults entry `{override /<g>@_global_.<g>: <set>}` of a vehicle set, checked
    (the group one of GROUPS but not the vehicle's own, the set shipped); None for any other entry."""
    if group != "vehicle" or not (isinstance(entry, dict) and len(entry) == 1):
        return None
    ((key, option),) = entry.items()
    m = _OVERRIDE.match(str(key))
    if m is None or m.group(1) != m.group(2) or m.group(1) not in GROUPS or m.group(1) == group:
        return None
    other = m.group(1)
    if not isinstance(option, str) or option not in parameter_sets(other):
        raise ValueError(f"{group}/{name}.yaml: {key}: no {other} set {option!r}; allowed: {parameter_sets(other)}")
    return other, option


def selected_sets(group: str, name: str, _seen: tuple = ()) -> dict[str, str]:
    """{other group: set} that the set `name` of `group` selects with its defaults list (`override /solver@_global_.
    solver: ros34pw2_stiff`; the sets it starts from first, its own entries on top), e.g. selected_sets("vehicle",
    "cooperrider") -> {"solver": "ros34pw2_stiff"}; {} for a set that selects none."""
    raw = _read_set(group, name, _seen)
    out: dict[str, str] = {}
    for entry in (raw.get("defaults", []) if isinstance(raw, dict) else []):
        if isinstance(entry, str) and entry != "_self_":
            out.update(selected_sets(group, entry, _seen + (name,)))
        elif (hit := _other_group(group, name, entry)) is not None:
            out[hit[0]] = hit[1]
    return out


def _convert(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType) and type(None) in args:   # an optional field, e.g. vehicle.bogie
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)]
        return _convert(value, inner[0], where) if len(inner) == 1 else value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return build(value, tp, where)
    if origin in (tuple, list):
        args = typing.get_args(tp)
        seq = list(value)
        if origin is tuple and args and args[-1] is not Ellipsis:
            return tuple(_convert(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(seq, args)))
        inner = args[0] if args else Any
        conv = [_convert(v, inner, f"{where}[{i}]") for i, v in enumerate(seq)]
        return tuple(conv) if origin is tuple else conv
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where}: expected an integer, got {value!r}")
        return int(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def build(node: Any, cls: type[T], where: str | None = None) -> T:
    """Build the frozen dataclass `cls` from a plain mapping (one key per field).

    Unknown and missing keys raise a ValueError that names them and lists the
    allowed ones; nested dataclass fields are built recursively, numbers,
    integers, flags and strings are checked by the fields' types.
    """
    where = where or cls.__name__
    if not isinstance(node, dict):
        raise ValueError(f"{where}: expected a mapping for {cls.__name__}, got {node!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(node) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(fields)}")
    kwargs = {}
    missing = []
    for name, f in fields.items():
        if name in node:
            kwargs[name] = _convert(node[name], hints[name], f"{where}.{name}")
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            missing.append(name)
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    return cls(**kwargs)


def parameter_set(group: str, name: str | None = None):
    """The dataclass of the set `name` of `group` (default DEFAULTS[group]), e.g.
    parameter_set("vehicle", "cooperrider") -> VehicleParams."""
    _check_group(group)
    name = DEFAULTS[group] if name is None else name
    return build(load_params(group, name), GROUPS[group], where=group)


def load_system(vehicle: str | VehicleParams | None = None, track: str | TrackParams | None = None,
                contact: str | ContactParams | None = None, solver: str | SolverParams | None = None,
                cache_dir: str | Path | None = None) -> System:
    """tcsim.System of the shipped parameter sets, each named (or given as its dataclass; None: DEFAULTS).

    cache_dir: the contact-table cache folder (tcsim.contact.contact_table; None: $TCSIM_CACHE_DIR, else
    the user's cache folder). A group left None takes the set that a vehicle named by its set selects
    (`selected_sets`: load_system("cooperrider") runs at solver set ros34pw2_stiff), else DEFAULTS; a set named or given
    here always wins. Example: load_system("hsfv1"), load_system("cooperrider", solver="default").
    """
    chosen = {}
    wanted = selected_sets("vehicle", DEFAULTS["vehicle"] if vehicle is None else vehicle) \
        if vehicle is None or isinstance(vehicle, str) else {}
    for group, value in (("vehicle", vehicle), ("track", track), ("contact", contact), ("solver", solver)):
        cls = GROUPS[group]
        if isinstance(value, cls):
            chosen[group] = value
        elif value is None or isinstance(value, str):
            chosen[group] = parameter_set(group, wanted.get(group) if value is None else value)
        else:
            raise ValueError(f"load_system: {group} must be the name of a set ({parameter_sets(group)}) or a "
                             f"{cls.__name__}; got {type(value).__name__}")
    return System(vehicle=chosen["vehicle"], track=chosen["track"],
                  contact=contact_table(chosen["contact"], cache_dir=cache_dir), solver=chosen["solver"])
