"""A run of the paper's manoeuvre, as frozen dataclasses read from TOML.

A :class:`Scenario` holds every value of Tables I and II, the manoeuvre's times
and speeds (Eqs 16-19) and the integrator's settings. It is read with
:func:`load_scenario` from a TOML file (stdlib ``tomllib``) whose tables mirror
the dataclasses::

    [robot]       urdf, tips, labels
    [initial]     base_x, base_y, base_phi_deg, joints_deg = {name = angle}
    [controller]  law, then that law's parameters        (ffdock.controllers)
    [foundation]  M_f, I_f, K_f, R_f                     (ffdock.impedance)
    [force_limit] law, then that law's parameters        (ffdock.impedance)
    [sensor]      tau                                    (ffdock.impedance)
    [object]      mass, inertia                          (ffdock.grasp)
    [contact]     law, then that law's parameters        (ffdock.grasp)
    [trajectory]  t0, t_end, A, R, hold
    [path]        law, then that law's parameters        (ffdock.paths)
    [solver]      method, rtol, atol, sample_dt, max_events, max_nfev
    [attitude]    law, then that law's parameters        (ffdock.attitude)

A law is chosen by name, ``law = "..."`` (:data:`ffdock.controllers.CONTROLLER_LAWS`,
:data:`ffdock.grasp.CONTACT_LAWS`,
:data:`ffdock.force_limit.FORCE_LIMIT_LAWS`, :data:`ffdock.path_laws.PATH_LAWS`,
:data:`ffdock.attitude.ATTITUDE_LAWS`), with its own parameters beside it; the
paper's laws are named ``"paper"`` and are the defaults. ``[adaptive]`` is the
paper's force-limit law's table under its earlier name (Eqs 14-15: F_lim, K_ini,
K_GP, K_GI, K_tau, R_tau), read as ``[force_limit]`` with ``law = "paper"``.

Every key is optional (the default is the ``paper`` scenario's value: Tables I
and II, and for the robot, its arms and Table I's joint angles the shipped
``scenarios/paper.toml``); an unknown key, a wrong type or an out-of-range value
raises :class:`~ffdock.errors.ScenarioError` naming the file and key and what is
accepted.

The tables' dataclasses live in ``ffdock._scenario_tables`` and the writing of a scenario
(:func:`scenario_to_dict`, :func:`scenario_to_toml`, :func:`field_docs`) in
``ffdock._scenario_writing``; this module reads TOML and applies overrides, and every name
is imported from here.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import tomllib
import typing
from collections.abc import Mapping
from functools import cache
from pathlib import Path

from ._data import BUILTIN, data_path
from ._scenario_tables import (
    _ALIAS,
    _LAWS,
    _SECTION_NAMES,
    _SECTIONS,
    _TOP,
    InitialConfig,
    RobotSpec,
    Scenario,
    SolverSettings,
    Trajectory,
    _key,
)
from ._scenario_writing import field_docs, scenario_to_dict, scenario_to_toml
from .composition import parse_parts
from .errors import InputError, ScenarioError, show
from .errors import key_as_typed as _dotted
from .plugins import GROUP

__all__ = [
    "BUILTIN",
    "InitialConfig",
    "RobotSpec",
    "Scenario",
    "SolverSettings",
    "Trajectory",
    "apply_overrides",
    "load_scenario",
    "parse_override",
    "scenario_from_dict",
    "field_docs",
    "scenario_to_dict",
    "scenario_to_toml",
    "override_where",
    "overridden_key",
    "value_text",
]


@cache  # typing.get_type_hints evaluates every annotation again: most of a load's time
def _section_types(cls) -> dict[str, object]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def override_where(key: object) -> str:
    """How a message names the override ``key`` of :func:`load_scenario`'s ``overrides``:
    ``overrides["object.mass"]``, as Python would index it. The command line names it
    ``--set object.mass`` (:func:`ffdock.cli.main` rewords the messages it prints)."""
    return f"overrides[{json.dumps(str(key))}]"


def overridden_key(where: str) -> str | None:
    """The key that :func:`override_where` named ``where``, or None if it names none."""
    if where.startswith('overrides["') and where.endswith('"]'):
        try:
            return json.loads(where[len("overrides[") : -1])
        except ValueError:
            return None
    return None


def value_text(value: object) -> str:
    """A value as written on the command line (TOML-like), for messages and CSV cells."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str | int):
        return str(value)
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return str(value)


def _as_float(where: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(
            where, f"got {show(value)} of type {type(value).__name__}", "expected a number"
        )
    try:
        return float(value)
    except OverflowError:  # tomllib reads integers of any size
        raise ScenarioError(
            where, f"got {show(value)}, too large for a float", "expected a number"
        ) from None


def _expect_type(where: str, value: object, hint: object) -> object:
    """Check a TOML value against a field's annotation; return it converted."""
    origin = typing.get_origin(hint)
    if hint is float:
        return _as_float(where, value)
    if hint == float | tuple[float, ...]:  # one number, or one per arm
        if isinstance(value, list | tuple):
            return tuple(_as_float(f"{where}[{i}]", v) for i, v in enumerate(value))
        return _as_float(where, value)
    if hint == float | tuple[tuple[float, ...], ...]:  # one number, or a matrix
        if isinstance(value, list | tuple):
            return _expect_type(where, value, tuple[tuple[float, ...], ...])
        return _as_float(where, value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(
                where, f"got {show(value)} of type {type(value).__name__}", "expected an integer"
            )
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(
                where, f"got {show(value)} of type {type(value).__name__}", "expected a string"
            )
        return value
    if origin is tuple and typing.get_origin(typing.get_args(hint)[0]) is tuple:
        if not isinstance(value, list | tuple):
            raise ScenarioError(where, f"got {show(value)}", "expected a list of lists of numbers")
        item = typing.get_args(hint)[0]
        return tuple(_expect_type(f"{where}[{i}]", v, item) for i, v in enumerate(value))
    if origin is tuple and typing.get_args(hint)[0] is float:
        args = typing.get_args(hint)
        n = None if args[-1] is Ellipsis else len(args)
        if not isinstance(value, list | tuple) or (n is not None and len(value) != n):
            size = "numbers" if n is None else f"{n} numbers"
            raise ScenarioError(where, f"got {show(value)}", f"expected a list of {size}")
        return tuple(_as_float(f"{where}[{i}]", v) for i, v in enumerate(value))
    if origin is tuple:
        item = typing.get_args(hint)[0]
        if not isinstance(value, list | tuple) or not all(
            isinstance(v, item) and not isinstance(v, bool) for v in value
        ):
            kind = "strings" if item is str else "integers"
            raise ScenarioError(where, f"got {show(value)}", f"expected a list of {kind}")
        return tuple(value)
    if origin is Mapping or hint is Mapping:
        if not isinstance(value, Mapping):
            raise ScenarioError(where, f"got {show(value)}", "expected a table of name = number")
        return {k: _as_float(f"{where}.{_key(k)}", v) for k, v in value.items()}
    raise AssertionError(f"unhandled annotation {hint!r}")  # a programming error, not user input


def scenario_from_dict(
    doc: Mapping[str, object], *, where: str = "scenario", base_dir: Path | None = None
) -> Scenario:
    """Build and validate a :class:`Scenario` from a nested mapping (a parsed TOML document).

    Parameters
    ----------
    doc : mapping
        Tables as in the module docstring; missing keys take their default.
    where : str
        Prefix of error messages (the file name).
    base_dir : Path, optional
        Directory against which a relative ``robot.urdf`` is resolved.

    Raises
    ------
    ScenarioError
        ``"<where>: <section.key>: <what is wrong>; <what is accepted>"``.
    """
    if not isinstance(doc, Mapping):
        raise ScenarioError(where, f"got {type(doc).__name__}", "expected a table")
    alias, target, alias_law = _ALIAS
    if alias in doc and target in doc:  # both tables of the paper's law: one, merged
        doc = _merge_alias(doc, where)
    kwargs: dict[str, object] = {}
    for key, value in doc.items():
        if key in _TOP:
            kwargs[key] = (
                parse_parts(where, value)
                if key == "parts"
                else _expect_type(f"{where}: {key}", value, str if key == "name" else int)
            )
            continue
        if key not in _SECTIONS and key != alias:
            raise ScenarioError(
                f"{where}: {_key(key)}",
                "unknown key",
                f"expected one of {['name', 'seed', *_SECTION_NAMES, 'parts']}",
            )
        if not isinstance(value, Mapping):
            raise ScenarioError(f"{where}: {key}", f"got {show(value)}", "expected a table")
        value = dict(value)
        section = target if key == alias else key
        if section in _LAWS:
            law = alias_law if key == alias else value.pop("law", _default_law(section))
            cls = _law_class(f"{where}: {key}.law", section, law)
        else:
            cls = _SECTIONS[key].default_factory().__class__
        types = _section_types(cls)
        fields_in: dict[str, object] = {}
        for fname, fvalue in value.items():
            if fname not in types:
                accepted = ["law", *types] if section in _LAWS and key != alias else list(types)
                raise ScenarioError(
                    f"{where}: {key}.{_key(fname)}",
                    "unknown key" + (f" for law {cls.law!r}" if section in _LAWS else ""),
                    f"expected one of {accepted}",
                )
            fields_in[fname] = _expect_type(f"{where}: {key}.{fname}", fvalue, types[fname])
        if key == "robot" and fields_in.get("urdf") and base_dir is not None:
            path = Path(str(fields_in["urdf"]))
            fields_in["urdf"] = str(path if path.is_absolute() else base_dir / path)
        if section == "force_limit":
            _check_force_limit(f"{where}: {key}.F_lim", fields_in.get("F_lim"))
        try:
            kwargs[section] = cls(**fields_in)
        except InputError as exc:
            field_name = exc.where.split(".", 1)[1] if "." in exc.where else exc.where
            raise ScenarioError(f"{where}: {key}.{field_name}", exc.wrong, exc.accepted) from None
    return Scenario(**kwargs)


def _default_law(section: str) -> str:
    """The law of a section's default (``"paper"``)."""
    return type(_SECTIONS[section].default_factory()).law


def _law_class(where: str, section: str, name: object) -> type:
    """The parameters' class of the law ``name`` of ``section``, or a one-line error listing the laws."""
    laws = _LAWS[section]
    if not isinstance(name, str) or name not in laws:
        plugin = (
            f", or a law an installed package declares as {section}.{name} in the "
            f"entry-point group {GROUP!r} (none does)"
            if isinstance(name, str) and name.isidentifier()
            else ""
        )
        raise ScenarioError(where, f"got {show(name)}", f"expected one of {list(laws)}{plugin}")
    return laws[name]


def _merge_alias(doc: Mapping[str, object], where: str) -> dict:
    """``doc`` with its ``[adaptive]`` table moved into ``[force_limit]`` (the paper's law)."""
    alias, target, alias_law = _ALIAS
    doc = dict(doc)
    old, new = doc.pop(alias), doc[target]
    if not isinstance(old, Mapping) or not isinstance(new, Mapping):
        raise ScenarioError(f"{where}: {alias}", f"got {show(old)}", "expected a table")
    law = new.get("law", _default_law(target))
    if law != alias_law:
        raise ScenarioError(
            f"{where}: {alias}",
            f"is the {alias_law!r} law's table, but {target}.law = {show(law)}",
            f"expected [{alias}] only with {target}.law = {alias_law!r}",
        )
    twice = sorted(set(old) & set(new))
    if twice:
        raise ScenarioError(
            f"{where}: {alias}.{_key(twice[0])}",
            f"is also given as {target}.{_key(twice[0])}",
            "expected each parameter once",
        )
    doc[target] = {**new, **old}
    return doc


def _check_force_limit(where: str, value: object) -> None:
    """F_lim is a magnitude: say so when a signed value (Table II's -40 N) is given."""
    if isinstance(value, float) and math.isfinite(value) and value < 0:
        raise ScenarioError(
            where,
            f"got {value!r} N, a signed force",
            "expected the magnitude of the force limit, a number > 0 N; both arms use it "
            "(Table II's -40 N for the left arm is the same limit pointing the other way)",
        )


def _resolve(path_or_name: str | Path) -> Path:
    text = str(path_or_name)
    if text in BUILTIN:
        return data_path("scenarios", f"{text}.toml")
    return Path(text)


def load_scenario(
    path_or_name: str | Path = "paper", overrides: Mapping[str, object] | None = None
) -> Scenario:
    """Read a scenario file (or a built-in one by name, :data:`BUILTIN`).

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or the name of a shipped scenario.
    overrides : mapping, optional
        ``{"section.key": value}`` applied on top of the file, validated the same way.
    """
    path = _resolve(path_or_name)
    accepted = f"expected a TOML scenario file or one of {list(BUILTIN)}"
    try:
        exists = path.is_file()
    except (OSError, ValueError) as exc:  # a NUL byte, a name too long for the file system
        raise ScenarioError(
            show(str(path_or_name)), f"is not a usable path ({exc})", accepted
        ) from None
    if not exists:
        raise ScenarioError(str(path_or_name), "no such file", accepted)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            str(path), f"is not valid TOML ({exc})", "expected a TOML document in UTF-8"
        ) from None
    except OSError as exc:
        raise ScenarioError(
            str(path), f"cannot be read ({exc.strerror or exc})", "expected a readable file"
        ) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(
            str(path), f"is not valid TOML ({exc})", "expected a TOML document"
        ) from None
    if not overrides:
        return scenario_from_dict(doc, where=str(path), base_dir=path.parent)
    doc = apply_overrides(doc, overrides, where=str(path))
    try:
        return scenario_from_dict(doc, where=str(path), base_dir=path.parent)
    except ScenarioError as exc:
        where_key = exc.where.removeprefix(f"{path}: ")
        key = _overridden(where_key, overrides)
        if key is None:
            raise
        index = where_key[len(key) :] if where_key.startswith(f"{key}[") else ""  # an entry's
        raise ScenarioError(f"{override_where(key)}{index}", exc.wrong, exc.accepted) from None


def _overridden(where: str, overrides: Mapping[str, object]) -> str | None:
    """The override a message about the key ``where`` (``section.key...``) is about, if any."""
    alias, target, _ = _ALIAS

    def canonical(key: str) -> str:
        return target + key[len(alias) :] if key.split(".")[0] == alias else key

    where = canonical(where)
    for key in overrides:
        if not isinstance(key, str):
            continue
        k = canonical(key)
        if where == k or k.startswith(where + ".") or where.startswith((k + ".", k + "[")):
            return key
    return None


def apply_overrides(
    doc: Mapping[str, object], overrides: Mapping[str, object], *, where: str = "overrides"
) -> dict:
    """Return a copy of ``doc`` with ``{"section.key": value}`` entries set (validated later).

    Two rules keep the law tables consistent. Setting ``<section>.law`` to another
    law than the document's drops the document's parameters of that section (they
    are the other law's); the override's own parameters of the section still
    apply, whatever their order. The paper's force-limit law has two table names,
    ``[force_limit]`` and ``[adaptive]``: an override of either goes to the one
    the document has.
    """
    out = {k: dict(v) if isinstance(v, Mapping) else v for k, v in doc.items()}
    alias, target, _ = _ALIAS
    items = []
    for dotted, value in overrides.items():
        if not isinstance(dotted, str):
            raise ScenarioError(
                f"{where}[{show(dotted)}]", "is not a section.key name", "expected e.g. object.mass"
            )
        parts = dotted.split(".")
        if dotted in _TOP:  # the scenario's own keys, beside its tables
            items.append((dotted, parts, value))
            continue
        if len(parts) < 2 or not all(parts):
            raise ScenarioError(
                override_where(dotted),
                "is not a section.key name",
                "expected e.g. 'object.mass'",
            )
        if parts[0] not in _SECTION_NAMES:
            raise ScenarioError(
                override_where(dotted),
                f"unknown section {parts[0]!r}",
                f"expected one of {_SECTION_NAMES}",
            )
        items.append((dotted, parts, value))
    # A change of law first, so that it cannot drop a parameter set beside it.
    items.sort(key=lambda item: item[1][1:] != ["law"])
    for dotted, parts, value in items:
        if dotted in _TOP:
            out[dotted] = value
            continue
        section = parts[0]
        if section == alias and target in out:
            section = target
        elif section == target and alias in out and target not in out and parts[1:] != ["law"]:
            section = alias
        if section in _LAWS and parts[1:] == ["law"]:
            table = out.get(section)
            current = table.get("law", _default_law(section)) if isinstance(table, dict) else None
            if value != current:
                out[section] = {}
                if section == target:
                    out.pop(alias, None)
        table = out.setdefault(section, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{where}: {section}", "is not a table", "expected a table")
        for depth, part in enumerate(parts[1:-1]):
            if part not in table:
                # A table the document does not give: the default's, merged into.
                seed = _default_table(section, table, part) if depth == 0 else None
                table[part] = dict(seed) if seed is not None else {}
            elif isinstance(table[part], Mapping):
                table[part] = dict(table[part])
            table = table[part]
            if not isinstance(table, dict):
                raise ScenarioError(
                    override_where(dotted), f"{part!r} is not a table", "expected a table key"
                )
        entry = _ENTRY.fullmatch(parts[-1])
        if entry is None:
            table[parts[-1]] = value
            continue
        # An entry of a list, ``object.twist0[2]``: of the document's list, else the default's.
        name, index = entry[1], int(entry[2])
        current = table.get(name)
        if current is None and len(parts) == 2:
            current = _default_value(section, table, name)
        if not isinstance(current, list | tuple) or index >= len(current):
            size = (
                f"a list of {len(current)}" if isinstance(current, list | tuple) else "not a list"
            )
            raise ScenarioError(
                override_where(dotted),
                f"{name!r} is {size}",
                "expected an index of an entry of a list key, e.g. object.twist0[2]",
            )
        table[name] = [*current[:index], value, *current[index + 1 :]]
    return out


#: A list's entry in an override's last part: ``twist0[2]``.
_ENTRY = re.compile(r"([A-Za-z0-9_-]+)\[([0-9]+)\]")


def _default_table(section: str, table: Mapping[str, object], name: str) -> Mapping | None:
    """The default value of the field ``name`` of ``section`` if it is a table (else None)."""
    value = _default_value(section, table, name)
    return value if isinstance(value, Mapping) else None


def _default_value(section: str, table: Mapping[str, object], name: str) -> object:
    """The default value of the field ``name`` of ``section`` (of its law), or None."""
    section = _ALIAS[1] if section == _ALIAS[0] else section
    if section in _LAWS:
        law = table.get("law", _default_law(section))
        cls = _LAWS[section].get(law) if isinstance(law, str) else None
        try:
            default = cls() if cls is not None else None
        except InputError:  # a law without defaults for every parameter (path "waypoints")
            default = None
    else:
        default = _SECTIONS[section].default_factory()
    return getattr(default, name, None) if default is not None else None


def parse_override(text: str) -> tuple[str, object]:
    """Parse ``KEY=VALUE`` from the command line; VALUE is read as a TOML value, else a string."""
    if "=" not in text:
        raise ScenarioError(
            f"--set {_dotted(text)}", "has no '='", "expected KEY=VALUE, e.g. object.mass=50"
        )
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key or not raw:
        raise ScenarioError(
            f"--set {_dotted(text)}", "has an empty key or value", "expected KEY=VALUE"
        )
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value
