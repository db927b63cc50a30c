"""YAML -> validated frozen dataclasses.

A user file is merged over ``default.yaml`` (so it only names what it changes); every key is
checked: unknown keys, wrong types, out-of-range values and missing files all raise
:class:`ConfigError` naming the file, the key path and what is allowed. Nothing half-runs.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration file is missing, malformed or holds a value outside its allowed range."""


def _deep_merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def read_yaml(path: Path) -> dict:
    """Read a YAML mapping; raise ConfigError if the file is missing or not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {e}") from e
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def _describe(meta: dict) -> str:
    lo, hi = meta.get("range", (None, None))
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if meta.get("choices"):
        return f"one of {list(meta['choices'])}"
    if lo is None and hi is None:
        return "any value"
    return f"in [{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]{unit}"


def _check_scalar(value: Any, tp: type, where: str, meta: dict) -> Any:
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        value = float(value)
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    else:  # pragma: no cover - schema bug
        raise TypeError(f"unsupported config type {tp}")
    choices = meta.get("choices")
    if choices and value not in choices:
        raise ConfigError(f"{where}: {value!r} is not allowed; expected {_describe(meta)}")
    lo, hi = meta.get("range", (None, None))
    if tp in (int, float) and ((lo is not None and value < lo) or (hi is not None and value > hi)):
        raise ConfigError(f"{where}: {value!r} is out of range; allowed {_describe(meta)}")
    return value


def _build(cls: type[T], data: Any, where: str) -> T:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping for {cls.__name__}, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; allowed keys: {sorted(fields)}")
    kwargs = {}
    for name, f in fields.items():
        key = f"{where}.{name}" if where else name
        if name not in data:
            raise ConfigError(f"{key}: missing (expected {_describe(dict(f.metadata))})")
        kwargs[name] = _convert(hints[name], data[name], key, dict(f.metadata))
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        try:
            validate()
        except ValueError as e:
            raise ConfigError(f"{where or cls.__name__}: {e}") from e
    return obj


def _convert(tp: Any, value: Any, where: str, meta: dict) -> Any:
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, where)
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            items = [_check_scalar(v, args[0], f"{where}[{i}]", meta) for i, v in enumerate(value)]
        else:
            if len(value) != len(args):
                raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
            items = [_check_scalar(v, a, f"{where}[{i}]", meta)
                     for i, (v, a) in enumerate(zip(value, args))]  # fmt: skip
        return tuple(items)
    if origin in (typing.Union, types.UnionType):
        raise TypeError(f"{where}: optional config values are not supported")  # pragma: no cover
    return _check_scalar(value, tp, where, meta)


def user_section(user: dict, section: tuple[str, ...], path: Path) -> dict:
    """The part of a user file at key path ``section`` ({} when absent)."""
    for i, key in enumerate(section):
        user = user.get(key, {})
        if not isinstance(user, dict):
            raise ConfigError(f"{path}: {'.'.join(section[:i + 1])} must be a mapping")
    return user


def load_dataclass(cls: type[T], default_path: Path, path: str | Path | None = None,
                   overrides: dict | None = None, *, section: tuple[str, ...] = (),
                   exclude: tuple[str, ...] = ()) -> T:  # fmt: skip
    """Load ``cls`` from ``default_path`` merged with an optional user file and overrides.

    Args:
        section: the key path of ``cls``'s part in the user file (() = its top level).
        exclude: top-level keys of that part that belong to other readers (skipped).

    Error messages name the user file when the bad value came from it.
    """
    data = read_yaml(default_path)
    source = Path(default_path)
    if path is not None:
        user = user_section(read_yaml(Path(path)), section, Path(path))
        user = {k: v for k, v in user.items() if k not in exclude}
        data = _deep_merge(data, user)
        source = Path(path)
    if overrides:
        data = _deep_merge(data, overrides)
    try:
        return _build(cls, data, "")
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
