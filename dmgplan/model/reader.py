"""Reading YAML configuration files with validation: every wrong key named by its path.

:class:`ConfigReader` wraps a parsed YAML mapping and reads typed values from it (numbers,
vectors, strings, mappings), raising :class:`~dmgplan.errors.ConfigError` with the key's path
(``regions.1.rect``) and the expected type. Tray configs, gripper models and object files all
read through it.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dmgplan.errors import ConfigError, InputError, check_mass

SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""PyYAML's safe loader, with libyaml's parser where PyYAML has it: the same safe constructor (the
same values), the text scanned in C (a tray config and its gripper about 15 ms sooner)."""


# ---------------------------------------------------------------------------- validation helpers
def load_yaml(path: Path) -> Any:
    """The mapping a YAML file holds (:data:`SAFE_LOADER`); :class:`ConfigError` naming the file
    and line when it is missing, not YAML or not a mapping (the error as PyYAML's own parser words
    it: the file is read again by it)."""
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text file") from exc
    try:
        data = yaml.load(text, Loader=SAFE_LOADER)
    except yaml.YAMLError:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark else ""
            raise ConfigError(f"{path}: invalid YAML{where}: {getattr(exc, 'problem', exc)}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level, got {type(data).__name__}")
    return data


class ConfigReader:
    """Typed access to a nested mapping that names the offending key path on error."""

    def __init__(self, data: dict, source: str, path: str = ""):
        self.data, self.source, self.path = data, source, path

    def _where(self, key) -> str:
        return f"{self.path}.{key}" if self.path else str(key)

    def fail(self, key, expected: str, got: Any = None) -> ConfigError:
        got_s = "" if got is None else f", got {got!r}"
        return ConfigError(f"{self.source}: key '{self._where(key)}': expected {expected}{got_s}")

    def check_keys(self, allowed: set[str]) -> None:
        for k in self.data:
            if k not in allowed:
                import difflib

                close = difflib.get_close_matches(str(k), [str(a) for a in allowed], n=1, cutoff=0.6)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise ConfigError(
                    f"{self.source}: unknown key '{self._where(k)}' ({hint}allowed: {', '.join(sorted(set(map(str, allowed))))})"
                )

    def has(self, key) -> bool:
        return key in self.data and self.data[key] is not None

    def raw(self, key, default=None):
        return self.data.get(key, default)

    def number(self, key, default=None, positive=False, nonneg=False) -> float:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, "a number (missing)")
            return float(default)
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(key, "a finite number", v)
        if positive and v <= 0:
            raise self.fail(key, "a positive number", v)
        if nonneg and v < 0:
            raise self.fail(key, "a number >= 0", v)
        return float(v)

    def mass(self, key, default=None, positive: bool = False) -> float:
        """A mass (kg) in the one wording of a bad mass (:func:`dmgplan.errors.check_mass`)."""
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, "a mass in kg (missing)")
            return float(default)
        try:
            return check_mass(self.data[key], f"{self.source}: key '{self._where(key)}'", positive)
        except InputError as exc:
            raise ConfigError(str(exc)) from None

    def string(self, key, default=None, choices=None) -> str:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, "a string (missing)")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise self.fail(key, "a string", v)
        if choices and v not in choices:
            raise self.fail(key, "one of " + ", ".join(choices), v)
        return v

    def vector(self, key, n: int | tuple[int, ...], default=None) -> np.ndarray:
        if key not in self.data or self.data[key] is None:
            if default is None:
                raise self.fail(key, f"a list of {n} numbers (missing)")
            return np.asarray(default, dtype=float)
        v = self.data[key]
        ns = (n,) if isinstance(n, int) else n
        if (
            not isinstance(v, list)
            or len(v) not in ns
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
        ):
            raise self.fail(key, f"a list of {' or '.join(map(str, ns))} finite numbers", v)
        return np.asarray(v, dtype=float)

    def boolean(self, key, default: bool) -> bool:
        if key not in self.data or self.data[key] is None:
            return default
        v = self.data[key]
        if not isinstance(v, bool):
            raise self.fail(key, "true or false", v)
        return v

    def pose(self, key, length_scale: float) -> np.ndarray:
        """A rigid pose ``{xyz: [x, y, z], rpy: [r, p, y]}`` (lengths in the file's units, angles in
        degrees, extrinsic x-y-z) as a 4x4 matrix in metres; the identity when ``key`` is absent."""
        T = np.eye(4)
        if self.has(key):
            from dmgplan.geometry.frames import rotation_from_rpy

            p = self.sub(key)
            p.check_keys({"xyz", "rpy"})
            T[:3, :3] = rotation_from_rpy(np.radians(p.vector("rpy", 3, [0, 0, 0])))
            T[:3, 3] = p.vector("xyz", 3, [0, 0, 0]) * length_scale
        return T

    def sub(self, key, required=True) -> ConfigReader | None:
        if key not in self.data or self.data[key] is None:
            if required:
                raise self.fail(key, "a mapping (missing)")
            return None
        v = self.data[key]
        if not isinstance(v, dict):
            raise self.fail(key, "a mapping", v)
        return ConfigReader(v, self.source, self._where(key))


UNIT_SCALE = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}


def bundled_dir() -> Path:
    """Folder of the bundled trays (the project's ``trays/``, installed as ``dmgplan_trays``)."""
    return Path(str(resources.files("dmgplan_trays")))
