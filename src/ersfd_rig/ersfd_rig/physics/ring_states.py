"""The elastic ring's contact states and the damper's ring models: the one table of their names.

Contact states (paper eq. 1-5, the text after eq. 5), reported with every film sample; the codes
are ersfd_msgs/BearingForces' ``contact_state`` constants (tests/ros checks that they agree):

- ``suspension`` (0): the ring floats, inner and outer films both squeeze (eq. 1-2);
- ``inner_bosses`` (1): the inner bosses touch the journal's race, the outer film squeezes;
- ``outer_bosses`` (2): the outer bosses touch the housing, the inner film squeezes;
- ``both_bosses`` (3): both boss rows touch, only the inner film between the bosses squeezes
  (eq. 4-5).

``damper.ring_state`` takes one of the ring models (how the state is decided: ``reduced``, the
paper's e1 = e2 = e3 reduction; ``dynamic``, the ring as its own body, :mod:`ring`; ``auto``, the
series films' split) or a contact state forced for the whole run.
"""
from __future__ import annotations

from ersfd_rig.physics.kernel_cache import kernel


SUSPENSION, INNER_BOSSES, OUTER_BOSSES, BOTH_BOSSES = 0, 1, 2, 3
CONTACT_STATES = ("suspension", "inner_bosses", "outer_bosses", "both_bosses")
"""Contact-state names, indexed by their code."""
RING_MODELS = ("reduced", "dynamic", "auto")
"""``damper.ring_state`` values whose contact state follows from the motion."""
RING_STATE_CHOICES = RING_MODELS + CONTACT_STATES
"""Every allowed ``damper.ring_state``."""


@kernel
def contact_state(inner: bool, outer: bool) -> int:
    """The contact-state code from which boss rows bear: ``inner`` (the inner bosses on the race),
    ``outer`` (the outer bosses on the housing); the code is ``INNER_BOSSES * inner + OUTER_BOSSES
    * outer`` (both: BOTH_BOSSES). numba-callable, so the film kernels share it."""
    if inner and outer:
        return BOTH_BOSSES
    if inner:
        return INNER_BOSSES
    if outer:
        return OUTER_BOSSES
    return SUSPENSION


def contact_state_label(code: int) -> str:
    """Display text of contact-state ``code`` ("inner bosses"), or ``state <code>`` if unknown."""
    code = int(code)
    return CONTACT_STATES[code].replace("_", " ") if 0 <= code < len(CONTACT_STATES) else f"state {code}"


CONTACT_STATE_LABELS = tuple(contact_state_label(k) for k in range(len(CONTACT_STATES)))
"""Display texts of the contact states, indexed by their code."""
