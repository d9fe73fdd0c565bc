"""The installed Python class of a ROS message type named ``pkg/msg/Type``, if its package imports.

ROS-free itself: it only asks importlib for the generated package, so a recording can be read
where ROS is not installed (the reader then decodes from the schema the file stores).
"""
from __future__ import annotations

import importlib
import re

_TYPE_NAME = re.compile(r"^([A-Za-z0-9_]+)/(msg|srv|action)/([A-Za-z0-9_]+)$")


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` if its package is importable, else None."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        return None
    package, kind, name = match.groups()
    try:
        module = importlib.import_module(f"{package}.{kind}")
    except ImportError:
        return None
    return getattr(module, name, None)
