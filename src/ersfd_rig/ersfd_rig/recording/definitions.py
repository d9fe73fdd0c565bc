"""Full message definitions for MCAP schemas, built as rosbag2's LocalMessageDefinitionSource does.

For a type ``pkg/msg/Type`` the schema is the text of ``share/pkg/msg/Type.msg`` followed, for
every non-primitive field type it uses (sorted, depth first, each type once), by a newline, a
line of 80 ``=``, ``MSG: dep_pkg/DepType`` and the dependency's own text (recursively). The
encoding is ``ros2msg``. If no ``.msg`` exists the same is done with ``.idl`` files
(``ros2idl``, ``IDL:`` delimiters, the root type also preceded by a delimiter). If the package
cannot be found at all, the definition is empty with an empty encoding (``unknown`` if the
type name is not ``pkg/[msg/]Type``), as rosbag2 writes it.

Packages are found through the ament index (``AMENT_PREFIX_PATH``, as rosbag2 does); when that
is unset (a plain venv of ROS 2 wheels), through the prefix of the importable Python package
``pkg`` and then ``sys.prefix``, where the wheels install ``share/``.
"""
from __future__ import annotations

import importlib.util
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

DELIMITER_RULE = "=" * 80
MAX_RECURSION_DEPTH = 50

_PACKAGE_TYPENAME = re.compile(r"^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$")
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_IDL_INCLUDE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
                         "uint16", "int32", "uint32", "int64", "uint64", "string"})
_FORMATS = {"msg": ("MSG", "ros2msg"), "idl": ("IDL", "ros2idl")}


@dataclass(frozen=True)
class MessageDefinition:
    """A schema for one ROS type: ``encoding`` (``ros2msg``/``ros2idl``/"") and the full text."""

    topic_type: str
    encoding: str
    text: str


class DefinitionNotFound(LookupError):
    """No definition file for a type in any searched package share directory."""


def package_share_directory(package: str) -> Path:
    """``share/<package>`` from the ament index, else beside the importable Python package."""
    if os.environ.get("AMENT_PREFIX_PATH"):
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory   # lazy: ROS only
        try:
            return Path(get_package_share_directory(package))
        except PackageNotFoundError:
            pass
    candidates = []
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.origin:
        # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py
        candidates.append(Path(spec.origin).parents[4])
    candidates.append(Path(sys.prefix))
    for prefix in candidates:
        share = prefix / "share" / package
        if share.is_dir():
            return share
    raise DefinitionNotFound(f"package '{package}' not found in the ament index, beside its Python "
                             f"package, or under {sys.prefix}/share")


def _dependencies(text: str, package: str, fmt: str) -> list[str]:
    if fmt == "idl":
        return sorted(set(_IDL_INCLUDE.findall(text)))
    deps = set()
    for name in _MSG_FIELD_TYPE.findall(text):
        if name in _PRIMITIVES:
            continue
        deps.add(name if "/" in name else f"{package}/{name}")
    return sorted(deps)


class DefinitionSource:
    """Builds and caches full definitions of message types from installed interface files."""

    def __init__(self):
        self._specs: dict[tuple[str, str], tuple[str, list[str]]] = {}

    def _spec(self, type_name: str, fmt: str) -> tuple[str, list[str]]:
        key = (type_name, fmt)
        if key not in self._specs:
            match = _PACKAGE_TYPENAME.match(type_name)
            if not match:
                raise ValueError(f"message type name '{type_name}' is not of the form pkg/msg/Type")
            package, name = match.groups()
            path = package_share_directory(package) / "msg" / f"{name}.{fmt}"
            try:
                text = path.read_text()
            except OSError as exc:
                raise DefinitionNotFound(f"{path}: {exc.strerror}") from exc
            self._specs[key] = (text, _dependencies(text, package, fmt))
        return self._specs[key]

    def _delimiter(self, type_name: str, fmt: str) -> str:
        return f"{DELIMITER_RULE}\n{_FORMATS[fmt][0]}: {type_name}\n"

    def _full_text(self, root: str, fmt: str) -> str:
        seen: set[str] = set()

        def append(type_name: str, depth: int) -> str:
            if depth <= 0:
                raise RecursionError(f"reached max recursion depth resolving definition of {root}")
            text, deps = self._spec(type_name, fmt)
            parts = [text]
            for dep in deps:
                if dep not in seen:
                    seen.add(dep)
                    parts.append("\n" + self._delimiter(dep, fmt) + append(dep, depth - 1))
            return "".join(parts)

        result = append(root, MAX_RECURSION_DEPTH)
        return result if fmt == "msg" else self._delimiter(root, fmt) + result

    def definition(self, topic_type: str) -> MessageDefinition:
        """The schema rosbag2 stores for ``topic_type`` (e.g. ``sensor_msgs/msg/Imu``)."""
        for fmt in ("msg", "idl"):
            try:
                return MessageDefinition(topic_type, _FORMATS[fmt][1], self._full_text(topic_type, fmt))
            except DefinitionNotFound:
                continue
            except ValueError:  # rosbag2: type name not understood, definition left empty
                return MessageDefinition(topic_type, "unknown", "")
        return MessageDefinition(topic_type, "", "")
