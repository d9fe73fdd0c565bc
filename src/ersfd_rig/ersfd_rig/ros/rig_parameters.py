"""The rig as node parameters: ``rig_file``, ``rig_overrides`` and ``damper_type``, loaded once."""
from __future__ import annotations

from ersfd_rig.physics.parameters import ParameterError, load_parameters, parse_overrides

from .parameters import declare


def declare_rig(node):
    """Declare ``rig_file``, ``rig_overrides`` and ``damper_type`` (read-only) and load the rig.

    ``rig_file``: YAML parameter file ('' = the shipped Table 1 rig); ``rig_overrides``:
    ``key=value`` strings as the CLI's ``--set``; ``damper_type``: '' (as the file), ersfd or sfd.
    Raises ParameterError (a ValueError) naming the bad key.
    """
    rig_file = declare(node, "rig_file", "", "rig parameter YAML file; empty: the shipped Table 1 rig",
                       read_only=True)
    overrides = declare(node, "rig_overrides", [""], "KEY=VALUE overrides of the rig file, as --set",
                        read_only=True)
    damper = declare(node, "damper_type", "", "damper model: ersfd | sfd; empty: as the rig file",
                     read_only=True)
    items = parse_overrides([o for o in overrides if o])
    if damper:
        if damper not in ("ersfd", "sfd"):
            raise ParameterError(f"parameter damper_type = {damper!r}; allowed: ersfd, sfd (or empty)")
        items["damper.type"] = damper
    return load_parameters(rig_file or None, items)
