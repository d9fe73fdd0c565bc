"""Node parameters declared with a description and, for numbers, the allowed range."""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType


def declare(node, name: str, default, description: str, lo=None, hi=None, read_only: bool = False):
    """Declare a parameter with a ParameterDescriptor; ``lo``/``hi`` add a Floating/IntegerRange.

    rclpy enforces the range on every later change and rejects it with a reason naming the
    bounds; node-specific checks go in the node's on-set-parameters callback.
    """
    descriptor = ParameterDescriptor(name=name, description=description, read_only=read_only)
    if lo is not None:
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f"parameter {name}: a range needs a numeric default, got {default!r}")
        if isinstance(default, int):
            descriptor.type = ParameterType.PARAMETER_INTEGER
            descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            descriptor.type = ParameterType.PARAMETER_DOUBLE
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                  step=0.0)]
    return node.declare_parameter(name, default, descriptor).value
