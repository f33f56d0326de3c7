"""Declaring node parameters with descriptors (description, range, read-only).

Each node lists its parameters as `Param`s; `declare_all` declares them with
ParameterDescriptors and returns their values as a plain namespace. Defaults
in code equal those in config/<node>.yaml (a test checks this), so a node
started with or without `--params-file` behaves the same.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

from rclpy.parameter import Parameter
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = True


_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


def _type_of(value) -> int:
    if isinstance(value, (list, tuple)):
        kinds = {type(v) for v in value}
        if kinds <= {int}:
            return ParameterType.PARAMETER_INTEGER_ARRAY
        if kinds <= {int, float}:
            return ParameterType.PARAMETER_DOUBLE_ARRAY
        raise TypeError(f"unsupported list parameter {value!r}")
    return _TYPES[type(value)]


def descriptor(p: Param) -> ParameterDescriptor:
    d = ParameterDescriptor(name=p.name, type=_type_of(p.default), read_only=p.read_only)
    d.description = p.description
    if p.choices:
        d.additional_constraints = "one of: " + ", ".join(p.choices)
    if p.min is not None and isinstance(p.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(p.min), to_value=float(p.max), step=0.0)]
    elif p.min is not None and isinstance(p.default, int) and not isinstance(p.default, bool):
        d.integer_range = [IntegerRange(from_value=int(p.min), to_value=int(p.max), step=1)]
    return d


def declare_all(node, params: list[Param]) -> SimpleNamespace:
    """Declare every parameter; raise ValueError naming a bad choice or range."""
    out = {}
    overrides = getattr(node, "_parameter_overrides", {})
    for p in params:
        # `-p duration:=3` arrives as an integer; accept it for a float parameter
        # (ROS would otherwise refuse it with a type error, a classic trap).
        given = overrides.get(p.name)
        if isinstance(p.default, float) and given is not None and given.type_ == Parameter.Type.INTEGER:
            overrides[p.name] = Parameter(p.name, value=float(given.value))
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        value = node.declare_parameter(p.name, default, descriptor(p)).value
        if isinstance(p.default, (list, tuple)):
            value = type(p.default)(value)
        if p.choices and value not in p.choices:
            raise ValueError(f"parameter {p.name}={value!r}: must be one of {p.choices}")
        out[p.name] = value
    return SimpleNamespace(**out)


def log_unknown_overrides(node) -> list[str]:
    """Log an error naming every parameter given to the node (`-p name:=value`, a params file)
    that it did not declare, and return their names.

    rclpy keeps such an override and ignores it, so a misspelt name (`-p presers:=2`) would
    silently leave the default in effect; the node runs on with its defaults, as ROS would.
    """
    unknown = sorted(n for n in getattr(node, "_parameter_overrides", {}) if not node.has_parameter(n))
    if unknown:
        node.get_logger().error(f"unknown parameter(s) {', '.join(unknown)}: not declared by this node, "
                                f"ignored (see --help)")
    return unknown


def defaults(params: list[Param]) -> dict:
    return {p.name: p.default for p in params}


def dataclass_params(instance, docs: dict) -> list[Param]:
    """Params for every field of a pure-core parameter dataclass.

    docs: field name -> (description, min, max) (min/max None for bool/str).
    A field without docs is an error, so a new core parameter cannot slip
    into a node undocumented.
    """
    out = []
    for name, value in vars(instance).items():
        if name not in docs:
            raise KeyError(f"parameter {name} of {type(instance).__name__} has no description")
        desc, lo, hi = docs[name]
        out.append(Param(name, value, desc, lo, hi))
    return out
