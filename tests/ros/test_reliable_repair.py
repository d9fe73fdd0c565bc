"""A rare reliable message sent in a burst of probe blocks reaches a busy reader promptly.

Bursts of large UDP datagrams overflow a reader's socket buffer now and then. A reliable writer
resends a lost sample only after its next heartbeat, and Fast DDS's default period is 3 s: an
event lost so waited up to 3 s, which a recorder stopped soon after never saw. The node
processes' environment (``child_environment``: UDP only, as the nodes run, and the rig's Fast DDS
profiles) must repair such a loss within a fraction of a second.

Truth: the event's publication time (same host clock). Under two CPU burners on top of the
peers, about a third of the events are lost at least once; with the default period their delays
spread to 3 s (the largest of them above 1 s but for a chance below 1e-3), with the rig's 0.1 s
they stay within a few tenths of a second. Bound: 1 s, and every event sent has arrived 1 s
after the last.
"""
import json
import subprocess
import sys
from pathlib import Path

from ersfd_rig.ros.launcher import child_environment

PEERS = Path(__file__).with_name("burst_peers.py")
SECONDS = 5.0          # of bursts
BOUND = 1.0            # s, largest delay allowed for an event
BURNERS = 2
LOAD_READERS = 2       # readers of the bursts beside the one that also takes the events


def test_an_event_lost_in_a_burst_of_probe_blocks_is_repaired_within_a_second():
    env = child_environment()
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(BURNERS)]
    peers = []
    try:
        peers = [subprocess.Popen([sys.executable, str(PEERS), role], env=env, stdout=subprocess.PIPE, text=True)
                 for role in ["receive"] + ["load"] * LOAD_READERS]
        publisher = subprocess.run([sys.executable, str(PEERS), "publish", str(SECONDS), str(BOUND),
                                    str(1 + LOAD_READERS)], env=env, capture_output=True, text=True, timeout=60)
        receiver = peers[0].communicate(timeout=30)[0]
    finally:
        for p in burners + peers:
            p.kill()
            p.wait()
    assert publisher.returncode == 0 and peers[0].returncode == 0, publisher.stderr
    sent, delays = int(publisher.stdout), json.loads(receiver)
    assert sent >= 10, f"only {sent} events sent"
    assert len(delays) == sent, f"{sent - len(delays)} of {sent} events missing {BOUND} s after the last"
    assert max(delays) < BOUND, f"events took up to {max(delays):.2f} s (> {BOUND} s): {sorted(delays)[-5:]}"
