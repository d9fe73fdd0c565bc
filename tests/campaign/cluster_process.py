"""A LocalCluster of N worker processes in its own process (``python cluster_process.py N``):
prints the scheduler address, runs until its stdin closes, then closes the cluster.

The tests connect to it with ``--scheduler``-style clients, so the cluster's processes (and the
multiprocessing resource tracker that lives as long as the process that spawned them) belong to
this process and end with it, not with the test session."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src" / "ersfd_rig"))

from ersfd_rig.campaign.cluster import local_cluster  # noqa: E402

if __name__ == "__main__":
    with local_cluster(int(sys.argv[1])) as cluster:
        print(cluster.scheduler_address, flush=True)
        sys.stdin.read()
