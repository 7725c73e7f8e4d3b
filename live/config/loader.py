"""Configuration: the defaults in ``config.yaml``, a user's file laid over them,
each value checked against ``SCHEMA``. Both the defaults and the bounds are
stated once, in ``live.config.sections`` (config.yaml's typed sections are
written from it).

A config is a plain nested dict, validated once here at the edge; stages take
the typed records they need (``SegmentParams`` and the like), built from it.
"""
from __future__ import annotations

import copy
import difflib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from live.config.sections import SCHEMA
from live.errors import ConfigError

# Sections that hold named entries (presets, performers, CC maps): their
# owners validate the entries, this module only checks they are mappings/lists.
NAMED_SECTIONS = ("presets", "performers", "cc_map")


def default_config_path() -> Path:
    """The shipped ``config.yaml``: inside the wheel, or at the top of a checkout."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "config.yaml", package.parent / "config.yaml"):
        if candidate.is_file():
            return candidate
    raise ConfigError("the default config.yaml is missing from the installation")


# libyaml's parser where PyYAML was built with it: the same safe subset, and
# config.yaml parses in milliseconds instead of a tenth of a second per command
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_yaml(path: Path, error: type[Exception] = ConfigError) -> Any:
    """``yaml.safe_load`` of a file; an unreadable file or bad YAML raises
    ``error`` with one line naming the file (and the line of the problem)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise error(f"{path}: cannot read ({err.strerror or err})") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a text file (binary)") from None
    try:
        return yaml.load(text, Loader=SAFE_LOADER)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or "invalid YAML"
        raise error(f"{path}: {problem}{where}") from None


def _read_yaml(path: Path) -> dict[str, Any]:
    data = load_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of sections")
    return data


def check_value(key: str, value: Any) -> Any:
    """Return ``value`` converted for ``key``, or raise ConfigError naming the bounds."""
    spec = SCHEMA.get(key)
    if spec is None:
        raise ConfigError(f"unknown key {key} ({_known_near(key)})")
    try:
        return spec.check(value)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{key} = {value!r}: must be {err}") from None


def _known_near(key: str) -> str:
    """What a mistyped key could have been, for its one-line error: the close
    match and what it allows, else the keys its section has."""
    section, _, name = key.partition(".")
    names = sorted(k.partition(".")[2] for k in SCHEMA if k.partition(".")[0] == section)
    if not names:
        sections = sorted({k.partition(".")[0] for k in SCHEMA} | set(NAMED_SECTIONS))
        return f"no section {section}; the sections are {', '.join(sections)}"
    close = difflib.get_close_matches(name, names, n=1)
    if close:
        near = f"{section}.{close[0]}"
        try:
            SCHEMA[near].check(object())
        except (TypeError, ValueError) as err:
            return f"did you mean {near}, {err}?"
        return f"did you mean {near}?"
    return f"{section} has {', '.join(names)}"


def _merge(base: dict[str, Any], over: Mapping[str, Any], origin: str) -> None:
    for section, body in over.items():
        if section in NAMED_SECTIONS:
            if body is None:
                continue
            if not isinstance(body, (dict, list)):
                raise ConfigError(f"{origin}: {section} must be a mapping or a list")
            if isinstance(body, dict) and isinstance(base.get(section), dict):
                base[section].update(copy.deepcopy(body))
            else:
                base[section] = copy.deepcopy(body)
            continue
        if not isinstance(body, dict):
            raise ConfigError(f"{origin}: section {section} must be a mapping of keys")
        target = base.setdefault(section, {})
        for name, value in body.items():
            key = f"{section}.{name}"
            try:
                target[name] = check_value(key, value)
            except ConfigError as err:
                raise ConfigError(f"{origin}: {err}") from None


def cross_check(config: Mapping[str, Any]) -> None:
    """Rules that involve more than one key (of a config with every key present)."""
    seg = config["segment"]
    if seg["min_notes"] > seg["max_notes"]:
        raise ConfigError("segment.min_notes must not exceed segment.max_notes")


def load_config(path: str | Path | None = None) -> dict[str, Any]:
    """The shipped defaults with the file at ``path`` (if any) laid over them."""
    default_path = default_config_path()
    config: dict[str, Any] = {}
    _merge(config, _read_yaml(default_path), str(default_path))
    if path is not None:
        user = Path(path)
        if not user.is_file():
            raise ConfigError(f"{user}: no such config file")
        _merge(config, _read_yaml(user), str(user))
    cross_check(config)
    return config


def with_value(config: Mapping[str, Any], key: str, value: Any) -> dict[str, Any]:
    """A copy of ``config`` with one checked value changed (live control)."""
    section, _, name = key.partition(".")
    checked = check_value(key, value)
    updated = copy.deepcopy(dict(config))
    updated.setdefault(section, {})[name] = checked
    cross_check(updated)
    return updated
