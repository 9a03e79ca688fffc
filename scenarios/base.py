"""What every scenario shares: the run context, configuration merging, tables and result files.

A scenario is a module ``scenarios/<name>.py`` with

- ``default_config() -> dict``: the full-size experiment (JSON-serialisable values);
- ``quick_config() -> dict``: overrides applied on top of the default by ``--quick`` (the CI size);
- ``run(config, ctx) -> dict``: JSON-serialisable results including ``results["table"] = {"title",
  "columns", "rows"}`` (printed in the terminal) and ``results["notes"]`` (plain statements, for
  example where the simulation does not reproduce the paper);
- optionally ``add_arguments(parser)`` and ``config_from_args(config, args)`` for its own flags.
"""

from __future__ import annotations

import copy
import json
import logging
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from common.atomic import atomic_write
from common.errors import ConfigError
from common.jsonable import to_jsonable
from common.keyvalue import split_assignment, split_list

from .limits import RELATIONS, Limit, check_stream_override, limits_for

__all__ = ["RunContext", "merge_config", "apply_config_overrides", "coerce_value", "check_config",
           "describe_config", "format_table", "write_json_atomic", "to_jsonable"]


def _progress_factory(enabled: bool):
    def progress(iterable: Iterable | None = None, total: int | None = None, desc: str = ""):
        from tqdm.auto import tqdm

        return tqdm(iterable, total=total, desc=desc, disable=not enabled, file=sys.stderr, leave=False,
                    dynamic_ncols=True, mininterval=0.5)

    return progress


@dataclass
class RunContext:
    """Everything a scenario's ``run`` gets besides its configuration."""

    seed: int
    recorder: Any
    data_dir: Path = Path("data")
    #: seed of the datasets a scenario collects or reads (``--data-seed``), apart from the run's
    #: ``seed`` so that changing the run seed reuses the data on disk
    data_seed: int = 0
    show_progress: bool = True
    workers: int = 1  # processes for independent work (scenarios.parallel); results do not depend on it
    log: logging.Logger = field(default_factory=lambda: logging.getLogger("testbed"))
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.progress = _progress_factory(self.show_progress)


def merge_config(base: dict, overrides: dict) -> dict:
    """Deep-merge ``overrides`` into a copy of ``base``; an unknown key raises naming the valid ones."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if key not in out:
            raise ConfigError(f"unknown configuration key {key!r}; valid: {', '.join(sorted(out))}")
        if isinstance(out[key], dict) and isinstance(value, dict):
            out[key] = merge_config(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


def _type_name(types: tuple[type, ...]) -> str:
    names = {bool: "true/false", int: "a whole number", float: "a number", str: "a string",
             type(None): "null", list: "a list", dict: "a section"}
    return " or ".join(names.get(t, t.__name__) for t in types)


def _json_or_text(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def _coerce_scalar(value: Any, types: tuple[type, ...]) -> Any:
    """``value`` (parsed JSON or raw text) as the first of ``types`` it can be; ``_NO`` otherwise."""
    for t in types:
        if t is type(None):
            if value is None or (isinstance(value, str) and value.strip().lower() in ("none", "null")):
                return None
        elif t is bool:
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.strip().lower() in _TRUE + _FALSE:
                return value.strip().lower() in _TRUE
        elif t is int:
            if isinstance(value, str):
                value_num = _json_or_text(value.strip())
            else:
                value_num = value
            if isinstance(value_num, bool):
                continue
            if isinstance(value_num, int):
                return value_num
            if isinstance(value_num, float) and math.isfinite(value_num) and value_num.is_integer():
                return int(value_num)
        elif t is float:
            v = value
            if isinstance(v, str):
                try:
                    v = float(v.strip())
                except ValueError:
                    continue
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            if not math.isfinite(v):
                continue
            return float(v)
        elif t is str:
            if isinstance(value, str):
                return value
        elif isinstance(value, t):
            return value
    return _NO


_NO = object()


def _types_of(default: Any, limit: Limit | None) -> tuple[type, ...]:
    if limit is not None and limit.types is not None:
        return limit.types
    if isinstance(default, bool):
        return (bool,)
    if isinstance(default, int):
        return (int,)
    if isinstance(default, float):
        return (float,)
    if isinstance(default, str):
        return (str,)
    if default is None:
        return (float, int, bool, str, type(None))
    return (type(default),)


def _element_types(default: list, limit: Limit | None) -> tuple[type, ...]:
    if limit is not None and limit.types is not None:
        return limit.types
    kinds = {type(v) for v in default}
    if kinds == {int, float}:
        return (float,)
    if len(kinds) == 1:
        return _types_of(default[0], None)
    return (float, int, bool, str, type(None))


def coerce_value(key: str, raw: Any, default: Any, limit: Limit | None = None, source: str = "--set") -> Any:
    """``raw`` (the text of ``--set key=raw``, or an already parsed value) as the type of ``default``.

    Numbers, booleans and strings must be of the default's type (an int is a float; ``true`` is not a
    number; non-finite numbers are refused); a list default takes a JSON list or comma-separated
    values, each coerced to the type of the default's elements; a section takes a JSON object whose
    keys are checked like the section's. Raises :class:`ConfigError` naming the key, the value and
    the type expected.
    """
    shown = raw if isinstance(raw, str) else json.dumps(raw)
    if isinstance(default, dict):
        value = _json_or_text(raw) if isinstance(raw, str) else raw
        if not isinstance(value, dict):
            raise ConfigError(f"{source} {key}={shown}: {key} is a section; give a JSON object or set its keys "
                              f"with {key}.KEY=VALUE (keys: {', '.join(sorted(default))})")
        out = copy.deepcopy(default)
        for sub, v in value.items():
            if sub not in default:
                raise ConfigError(f"{source} {key}={shown}: {key} has no key {sub!r}; valid: "
                                  f"{', '.join(sorted(default))}")
            out[sub] = coerce_value(f"{key}.{sub}", v, default[sub], None, source)
        return out
    if isinstance(default, list):
        value = raw
        if isinstance(raw, str):
            text = raw.strip()
            value = _json_or_text(text)
            if not isinstance(value, list):
                # a bracketed list of bare words ("[OM-ELM,OMKC(S,D)]") is no JSON: split inside the brackets
                bare = text[1:-1] if text.startswith("[") and text.endswith("]") else text
                value = split_list(bare, what=f"{source} {key}=", error=ConfigError)
        if not isinstance(value, list):
            raise ConfigError(f"{source} {key}={shown}: {key} must be a list, e.g. {json.dumps(default)}")
        types = _element_types(default, limit)
        items = []
        for i, v in enumerate(value):
            item = _coerce_scalar(v, types)
            if item is _NO:
                raise ConfigError(f"{source} {key}={shown}: element {i} ({v!r}) of {key} must be "
                                  f"{_type_name(types)}")
            items.append(item)
        return items
    types = _types_of(default, limit)
    value = _coerce_scalar(raw, types)
    if value is _NO:
        raise ConfigError(f"{source} {key}={shown}: {key} must be {_type_name(types)} (finite), got {shown!r}")
    return value


def apply_config_overrides(config: dict, assignments: Iterable[str], scenario: str | None = None) -> dict:
    """Apply ``key.sub=value`` assignments, each value coerced to the type of the value it replaces.

    ``scenario`` names the table of :mod:`scenarios.limits` whose declared types widen a default's
    (a ``None`` default, a name-or-index key). Ranges are checked by :func:`check_config`.
    """
    limits = limits_for(scenario)
    out = copy.deepcopy(config)
    for text in assignments:
        parts, raw = split_assignment(text, what="--set", form="KEY=VALUE (nested keys with dots)", error=ConfigError)
        key = ".".join(parts)
        node = out
        for i, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                where = ".".join(parts[:i]) or "the configuration"
                valid = ", ".join(sorted(node)) if isinstance(node, dict) else "(not a section)"
                raise ConfigError(f"--set {text!r}: {where} has no key {part!r}; valid: {valid}")
            if i == len(parts) - 1:
                node[part] = coerce_value(key, raw, node[part], limits.get(key))
            else:
                node = node[part]
    return out


def _leaves(config: dict, prefix: str = ""):
    for key, value in config.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _leaves(value, dotted + ".")
        else:
            yield dotted, value


def _get(config: dict, dotted: str) -> Any:
    node: Any = config
    for part in dotted.split("."):
        node = node[part]
    return node


def check_config(config: dict, defaults: dict, scenario: str | None = None) -> None:
    """Check every value of ``config`` against its default's type and the limits of ``scenario``.

    Also checks each entry of ``config["stream_overrides"]`` (see
    :func:`scenarios.limits.check_stream_override`). Raises :class:`ConfigError` naming the key, the
    value and what is allowed.
    """
    limits = limits_for(scenario)
    for key, value in _leaves(config):
        try:
            default = _get(defaults, key)
        except (KeyError, TypeError):
            continue
        if default is not None and value is not None or key in limits:
            # the value as it would come from --set: a type mismatch from another source is caught too
            try:
                coerced = coerce_value(key, value, default, limits.get(key), source="config")
            except ConfigError:
                types = (_element_types(default, limits.get(key)) if isinstance(default, list)
                         else _types_of(default, limits.get(key)))
                what = "a list of " if isinstance(default, list) else ""
                raise ConfigError(f"configuration {key}={json.dumps(to_jsonable(value))}: {key} must be "
                                  f"{what}{_type_name(types)}") from None
            if coerced != value and not (isinstance(value, (int, float)) and coerced == value):
                _set(config, key, coerced)
            value = coerced
        limit = limits.get(key)
        if limit is not None:
            problem = limit.problem(value)
            if problem is not None:
                raise ConfigError(f"configuration {key}={json.dumps(to_jsonable(value))}: {key} {problem}; "
                                  f"allowed: {limit.describe()}")
    for relation in RELATIONS.get(scenario or "", []):
        problem = relation(config)
        if problem is not None:
            raise ConfigError(f"configuration: {problem}")
    for text in config.get("stream_overrides", []) or []:
        check_stream_override(str(text))


def _set(config: dict, dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    node = config
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def describe_config(config: dict, scenario: str | None = None) -> str:
    """``key = value  (type; allowed values)`` for every value, as ``--show-config`` prints it."""
    limits = limits_for(scenario)
    lines = []
    for key, value in _leaves(config):
        limit = limits.get(key)
        if isinstance(value, list):
            types = _element_types(value, limit) if value or limit else ("any",)
            kind = "list of: " + (_type_name(types) if types != ("any",) else "any values")
        else:
            kind = _type_name(_types_of(value, limit))
        allowed = limit.describe() if limit is not None else "any"
        lines.append(f"{key} = {json.dumps(to_jsonable(value))}  ({kind}; allowed: {allowed})")
    return "\n".join(lines)


def write_json_atomic(path: str | os.PathLike, payload: Any) -> Path:
    """Write JSON to ``path`` through a temporary file and a rename (no half-written file on failure)."""
    text = json.dumps(to_jsonable(payload), indent=2) + "\n"
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def _cell(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return "-"
        if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
            return f"{v:.3e}"
        return f"{v:.4g}"
    if value is None:
        return "-"
    return str(value)


def format_table(table: dict) -> str:
    """Render ``{"title", "columns", "rows"}`` as an aligned plain-text table."""
    columns = [str(c) for c in table.get("columns", [])]
    rows = [[_cell(v) for v in row] for row in table.get("rows", [])]
    widths = [max([len(c)] + [len(r[i]) for r in rows if i < len(r)]) for i, c in enumerate(columns)]

    def line(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths)))

    out = []
    if table.get("title"):
        out.append(str(table["title"]))
    out.append(line(columns))
    out.append("  ".join("-" * w for w in widths))
    out.extend(line(r) for r in rows)
    return "\n".join(out)
