# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Typed, validated node parameters.

Each node lists its parameters as :class:`ParamSpec` (name, typed default, unit and meaning, a check).
:func:`declare_parameters` declares them with descriptors (so ``ros2 param describe`` shows the text, and
rclpy enforces the ranges: ``IntegerRange`` / ``FloatingPointRange``), validates the start values (raising
:class:`ParameterError` with every reason), and installs a ``set_parameters`` callback that refuses read-only
parameters and values that fail their check, with the reason in the result. A parameter-set request out of
range is refused by rclpy itself, before the callback, with its own reason ("Parameter X out of range Min: ..,
Max: .., value: ..").
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = [
    "ParamSpec",
    "ParameterError",
    "declare_parameters",
    "existing_path",
    "existing_paths",
    "finite",
    "in_range",
    "resolve_path",
]

Check = Callable[[Any], str | None]


class ParameterError(ValueError):
    """A parameter value that the node refuses; the message lists every bad parameter and why."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter.

    Attributes:
        name: parameter name.
        default: typed default (float, int, bool, str or a list of one of them).
        description: meaning and unit, shown by ``ros2 param describe``.
        read_only: True for what is only read at start (changing it needs a restart).
        check: returns an error text for a bad value, None for a good one.
        array_type: the element type of a list parameter whose default is empty.
        minimum, maximum: range for the descriptor (and checked) for numbers.
    """

    name: str
    default: Any
    description: str
    read_only: bool = True
    check: Check | None = None
    array_type: Parameter.Type | None = None
    minimum: float | None = None
    maximum: float | None = None

    def validate(self, value: Any) -> str | None:
        if isinstance(value, float) and not math.isfinite(value):
            return f"{self.name} must be finite, got {value}"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if self.minimum is not None and value < self.minimum:
                return f"{self.name} must be >= {self.minimum}, got {value}"
            if self.maximum is not None and value > self.maximum:
                return f"{self.name} must be <= {self.maximum}, got {value}"
        if self.check is not None:
            msg = self.check(value)
            if msg:
                return f"{self.name}: {msg}"
        return None


def finite(n: int | None = None) -> Check:
    """Check for a list of finite numbers (of length ``n`` if given)."""

    def check(value: Any) -> str | None:
        vals = list(value)
        if n is not None and len(vals) != n:
            return f"expected {n} numbers, got {len(vals)}"
        if not all(math.isfinite(float(v)) for v in vals):
            return f"numbers must be finite, got {vals}"
        return None

    return check


def odd(value: int) -> str | None:
    """Check for an odd integer (a kernel or window size in pixels, centred on its pixel)."""
    return None if value % 2 == 1 else "must be odd"


def one_of(options: Sequence[str]) -> Check:
    """Check for a string among ``options``."""

    def check(value: Any) -> str | None:
        return None if value in options else f"must be one of {', '.join(options)}, got {value!r}"

    return check


def in_range(lo: float, hi: float) -> Check:
    """Check for each element of a list lying in ``[lo, hi]``."""

    def check(value: Any) -> str | None:
        bad = [v for v in value if not lo <= v <= hi]
        return f"values must lie in [{lo}, {hi}], got {bad}" if bad else None

    return check


def resolve_path(value: str) -> Path:
    """A path parameter as the node uses it: ``~`` expanded, made absolute, symlinks followed."""
    return Path(value).expanduser().resolve()


def _path_error(value: str, kind: str, suffixes: Sequence[str]) -> str | None:
    if "\x00" in value:
        return f"{value!r} contains a NUL byte"
    path = resolve_path(value)
    if kind == "dir":
        if not path.is_dir():
            return f"{value!r} (resolved {path}) is not an existing folder"
    else:
        if not path.is_file():  # (also refuses devices, FIFOs and sockets: they are not regular files)
            return f"{value!r} (resolved {path}) is not an existing regular file"
        if suffixes and not any(path.name.lower().endswith(x) for x in suffixes):
            return f"{value!r} (resolved {path}) must end in one of {', '.join(suffixes)}"
    if not os.access(path, os.R_OK | (os.X_OK if kind == "dir" else 0)):
        return f"{value!r} (resolved {path}) is not readable"
    return None


def existing_path(kind: str = "file", suffixes: Sequence[str] = (), optional: bool = True) -> Check:
    """Check for a path parameter: ``''`` is allowed if ``optional``; otherwise, resolved
    (:func:`resolve_path`), it must be an existing readable regular file (``kind='file'``, with one of
    ``suffixes`` if given) or folder (``kind='dir'``)."""

    def check(value: Any) -> str | None:
        if not value:
            return None if optional else "a path is required"
        return _path_error(str(value), kind, suffixes)

    return check


def existing_paths(kind: str = "dir") -> Check:
    """:func:`existing_path` for each element of a list parameter."""

    def check(value: Any) -> str | None:
        errors = [e for v in value if (e := _path_error(str(v), kind, ()))]
        return "; ".join(errors) or None

    return check


#: the widest int64 range (an IntegerRange needs both ends)
_INT64 = (-(2**63), 2**63 - 1)


def _descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """Descriptor with the description and, for a number with ``minimum`` / ``maximum``, a real range:
    ``IntegerRange`` or ``FloatingPointRange`` (an open end is the int64 limit or infinity). rclpy enforces it
    at declaration and on every parameter-set request, and ``ros2 param describe`` shows it;
    :meth:`ParamSpec.validate` checks the same range, with the node's own message."""
    desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.minimum is None and spec.maximum is None or isinstance(spec.default, bool):
        return desc
    if isinstance(spec.default, int):
        lo = _INT64[0] if spec.minimum is None else math.ceil(spec.minimum)
        hi = _INT64[1] if spec.maximum is None else math.floor(spec.maximum)
        desc.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
    elif isinstance(spec.default, float):
        lo = -math.inf if spec.minimum is None else float(spec.minimum)
        hi = math.inf if spec.maximum is None else float(spec.maximum)
        desc.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    return desc


def _out_of_range(spec: ParamSpec, exc: InvalidParameterValueException) -> str:
    """The node's message for a start value that rclpy refused by the descriptor's range (rclpy's reason holds
    "value: <v>"; the same check on <v> gives the text the node gives for every other bad value)."""
    m = re.search(r"value: ([-+\w.]+)", str(exc))
    if m:
        try:
            v = float(m.group(1)) if isinstance(spec.default, float) else int(m.group(1))
        except ValueError:
            v = None
        if v is not None and (msg := spec.validate(v)):
            return msg
    return f"{spec.name}: {exc}"


def declare_parameters(
    node: Node,
    specs: Sequence[ParamSpec],
    on_change: Callable[[list[Parameter]], None] | None = None,
) -> dict[str, Any]:
    """Declare, validate and return ``{name: value}``; refuse bad values later through set_parameters.

    ``on_change`` is called with the new parameters once all of them passed their checks (so a node
    applies only valid values).

    Raises:
        ParameterError: one or more start values fail their checks (all reasons in the message).
    """
    by_name = {s.name: s for s in specs}
    values: dict[str, Any] = {}
    errors: list[str] = []
    for spec in specs:
        desc = _descriptor(spec)
        if isinstance(spec.default, list) and not spec.default:
            if spec.array_type is None:
                raise TypeError(f"{spec.name}: an empty list default needs array_type")
            value = node.declare_parameter(spec.name, spec.array_type, desc).value
            value = [] if value is None else list(value)
        else:
            try:
                value = node.declare_parameter(spec.name, spec.default, desc).value
            except InvalidParameterValueException as exc:  # a start value outside the descriptor's range
                errors.append(_out_of_range(spec, exc))
                continue
            if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
                value = list(value)
        err = spec.validate(value)
        if err:
            errors.append(err)
        values[spec.name] = value
    if errors:
        raise ParameterError("invalid parameters: " + "; ".join(errors))

    def on_set(params: list[Parameter]) -> SetParametersResult:
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            err = spec.validate(p.value)
            if err:
                return SetParametersResult(successful=False, reason=err)
        if on_change is not None:
            on_change(params)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values
