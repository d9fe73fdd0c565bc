"""Parameter campaigns: the paper's studies (Figures 4-6) and custom sweeps, on one machine or Dask.

ROS-free. ``studies`` defines each study as a family of variants (dotted-key overrides of the
rig), ``variant`` computes a batch of variants (harmonic-balance curve, refined peaks, batched
run-up order-tracked with the rig's 1X tracker), ``cluster`` runs the batches on Dask with a
cache by parameter hash, ``output`` writes the CSV/JSON files and ``reproduction`` turns the
studies' JSON into docs/paper-reproduction.md with verdicts computed from the numbers.
"""
