"""Views of a run: Rerun recording with its blueprint, matplotlib figures and the run report.

- :mod:`.rerun_views`: :class:`RunUpViews`, logs a run session (:mod:`ersfd_rig.analysis.session`)
  to Rerun (``.rrd``, viewer, server); :mod:`.background`: any views' calls made on a worker
  thread (the live analysis node's).
- :mod:`.figures` / :mod:`.report`: PNG figures and the Markdown/HTML summary.
"""
