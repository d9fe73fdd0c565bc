"""The run's analyzer and the ramp directions' analyzers, order-tracking a block once where they agree.

:class:`~ersfd_rig.analysis.session.RunUpSession` feeds every block to the run's
:class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` and then to the analyzer of the current ramp
direction. The two see the same blocks except around a turn-around, where the direction's
analyzer restarts its order tracker (a sequence gap) and the run's does not. Order tracking is
most of an analyzer's cost, so:

- :class:`LeadAnalyzer` (the run's) remembers the input and the revolutions of its tracker's
  last update;
- :class:`FollowingAnalyzer` (a direction's) tracks with its own tracker after each restart
  until that tracker's state is identical to the lead's (every instance attribute equal bit
  for bit), then takes the lead's revolutions for each block the lead tracked with the same
  input, instead of computing them again. A tracker is deterministic, so identical state and
  input give identical revolutions: the results are exactly those of independent analyzers.

After a turn-around the states meet within a few blocks (once both trackers have closed a
revolution inside a block they both continued from the previous one). The follower must be fed
after its lead, with blocks the lead was fed; when it skips one of the lead's blocks its
sequence gap restarts it, so it never follows a lead it is out of step with.
"""
from __future__ import annotations

import numpy as np

from ersfd_rig.analysis.order_tracking import OrderTracker, OrderTrackResult
from ersfd_rig.analysis.run_up import RunUpAnalyzer


def _identical(a, b) -> bool:
    """True if ``a`` and ``b`` are equal bit for bit (arrays, numbers, tuples/lists of them, None)."""
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_identical, a, b))
    if isinstance(a, (np.ndarray, np.generic, float, complex)):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


def _same_input(a: tuple, b: tuple) -> bool:
    return all(u is v or _identical(np.asarray(u), np.asarray(v)) for u, v in zip(a, b))


def same_state(a: OrderTracker, b: OrderTracker) -> bool:
    """True if two trackers hold identical state, so equal input gives them equal output."""
    va, vb = vars(a), vars(b)
    return va.keys() == vb.keys() and all(_identical(va[k], vb[k]) for k in va)


class _RememberingTracker:
    """The lead's tracker: an OrderTracker that keeps its last update's input and result."""

    def __init__(self, tracker: OrderTracker):
        self.tracker = tracker
        self.updates = 0
        self.last_input: tuple | None = None
        self.last_result: OrderTrackResult | None = None   # None: the last update raised

    def update(self, *inputs) -> OrderTrackResult:
        self.updates += 1
        self.last_input, self.last_result = inputs, None
        self.last_result = self.tracker.update(*inputs)
        return self.last_result


class _FollowingTracker:
    """A follower's tracker: its own OrderTracker until in step with the lead's, then the lead's results."""

    def __init__(self, own: OrderTracker, owner: "FollowingAnalyzer"):
        self._own: OrderTracker | None = own   # None once in step with the lead
        self._owner = owner
        self._lead: _RememberingTracker | None = None
        self._lead_updates = 0

    def update(self, *inputs) -> OrderTrackResult:
        lead = self._owner.lead.tracker
        if self._own is None:
            if not (lead is self._lead and lead.updates == self._lead_updates + 1
                    and lead.last_result is not None and _same_input(lead.last_input, inputs)):
                raise RuntimeError("FollowingAnalyzer: fed a block its lead did not track just before; "
                                   "feed the lead first with every block (see shared_analyzers)")
            self._lead_updates = lead.updates
            self._owner.last_revolutions = lead.last_result
            return lead.last_result
        self._owner.last_revolutions = None
        result = self._owner.last_revolutions = self._own.update(*inputs)
        self._owner.blocks_tracked_alone += 1
        if (lead.last_result is not None and _same_input(lead.last_input, inputs)
                and same_state(self._own, lead.tracker)):
            self._own, self._lead, self._lead_updates = None, lead, lead.updates
        return result


class LeadAnalyzer(RunUpAnalyzer):
    """A :class:`RunUpAnalyzer` whose tracker remembers its last block (module docstring)."""

    def _new_tracker(self) -> _RememberingTracker:
        return _RememberingTracker(super()._new_tracker())

    @property
    def tracker(self) -> _RememberingTracker:
        return self._tracker


class FollowingAnalyzer(RunUpAnalyzer):
    """A :class:`RunUpAnalyzer` with the lead's settings that reuses the lead's order tracking.

    ``blocks_tracked_alone``: blocks its own tracker had to track (the rest came from the lead).
    ``last_revolutions``: the revolutions its last tracked block completed.
    """

    def __init__(self, lead: LeadAnalyzer):
        self.lead = lead
        self.blocks_tracked_alone = 0
        self.last_revolutions: OrderTrackResult | None = None
        super().__init__(lead.channel_names, lead.operating_range, lead.speed_resolution, lead.min_prominence)

    def _new_tracker(self) -> _FollowingTracker:
        return _FollowingTracker(super()._new_tracker(), self)
