"""The one validation pattern of every config dataclass.

A config section subclasses ``CheckedConfig``: on construction (directly, through
``dataclasses.replace`` or through Hydra's ``OmegaConf.to_object``) every field is checked
against its declared type (a float must be finite: inf or nan in a config is always a
typo or an overflow, and would only surface later as a NaN loss), then the section's own
``validate()`` checks ranges. Errors
name the key as a command-line override spells it (``env.n_humans=5 is invalid: ...``),
so a user can fix the line they typed.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
import typing
from typing import ClassVar


class CheckedConfig:
    section: ClassVar[str] = ""  # the Hydra group this dataclass fills ("" for the top level)

    def __post_init__(self):
        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):
            check_type(self, f.name, hints[f.name])
        self.validate()

    def validate(self) -> None:
        """Range checks of this section; call ``self.require`` for each rule."""

    def key(self, name: str) -> str:
        return f"{self.section}.{name}" if self.section else name

    def require(self, ok: bool, name: str, what: str) -> None:
        if not ok:
            raise ValueError(f"{self.key(name)}={getattr(self, name)!r} is invalid: {what}")


def _is(value, kind) -> bool:
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    return isinstance(value, kind)


def check_type(cfg: CheckedConfig, name: str, kind) -> None:
    """Raise TypeError naming the key when ``cfg.name`` is not of the declared ``kind``
    (``int``, ``float``, ``str``, ``bool``, ``list[...]``, ``X | None`` or a config dataclass)."""
    value = getattr(cfg, name)
    if kind is typing.Any:  # a field whose validate() checks its values (e.g. resume: true, false or "auto")
        return
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):  # X | None: None or an X
        (kind,) = [a for a in typing.get_args(kind) if a is not type(None)]
        if value is None:
            return
        origin = typing.get_origin(kind)
    item = None
    if origin is list:
        (item,) = typing.get_args(kind)
        if isinstance(value, tuple):
            value = list(value)
            object.__setattr__(cfg, name, value)
        ok = isinstance(value, list) and all(_is(v, item) for v in value)
        what = f"a list of {item.__name__}"
    else:
        ok, what = _is(value, kind), kind.__name__
    if not ok:
        raise TypeError(f"{cfg.key(name)}={value!r} has the wrong type: expected {what}, got {type(value).__name__}")
    floats = value if origin is list and item is float else [value] if kind is float else []
    if not all(math.isfinite(v) for v in floats):
        raise ValueError(f"{cfg.key(name)}={value!r} is invalid: must be finite (not inf or nan)")
    if kind is float and not isinstance(value, float):
        object.__setattr__(cfg, name, float(value))
    if kind is int and not isinstance(value, int):
        object.__setattr__(cfg, name, int(value))
