"""The recording's fsync runs on a thread of its own: the writer never waits for the disk, and
closing the file still syncs it."""
import errno
import os
import threading
import time

import pytest
from mcap.reader import make_reader
from std_msgs.msg import String
from rclpy.serialization import serialize_message

from ersfd_rig.recording import BagWriter, DefinitionSource, TopicMetadata
from ersfd_rig.recording.errors import RecordingError
from ersfd_rig.recording.file_sync import BackgroundFsync

TIMEOUT = 10.0   # s, for waits that end at once when the code is right


class _SlowDisk:
    """An fsync that notes each call's thread and, while ``gate`` is clear, waits for it."""

    def __init__(self, gate: threading.Event | None = None, fail: bool = False):
        self.threads: list[int] = []
        self.started = threading.Semaphore(0)
        self.gate, self.fail = gate, fail

    def __call__(self, fd: int) -> None:
        self.threads.append(threading.get_ident())
        self.started.release()
        if self.gate is not None:
            assert self.gate.wait(TIMEOUT)
        if self.fail:
            raise OSError(errno.EIO, os.strerror(errno.EIO))


def test_a_request_returns_while_the_disk_is_slow_and_requests_meanwhile_make_one_more_sync(tmp_path):
    gate = threading.Event()
    disk = _SlowDisk(gate)
    with open(tmp_path / "f", "wb") as f:
        sync = BackgroundFsync(f.fileno(), tmp_path / "f", fsync=disk)
        sync.request()
        assert disk.started.acquire(timeout=TIMEOUT)   # the thread is in its fsync, held by the disk
        for _ in range(5):
            sync.request()                              # returns although that fsync has not ended
        gate.set()
        assert disk.started.acquire(timeout=TIMEOUT)   # one more, for all five
        sync.close()                                    # and the close's own, on this thread
    assert disk.started.acquire(timeout=0) and not disk.started.acquire(timeout=0.2)
    me = threading.get_ident()
    assert len(disk.threads) == 3 and disk.threads[:2].count(me) == 0 and disk.threads[2] == me
    assert sync.syncs == 2


def test_a_failed_sync_is_raised_naming_the_file(tmp_path):
    disk = _SlowDisk(fail=True)
    with open(tmp_path / "f", "wb") as f:
        sync = BackgroundFsync(f.fileno(), tmp_path / "f", fsync=disk)
        sync.request()
        assert disk.started.acquire(timeout=TIMEOUT)
        deadline = time.monotonic() + TIMEOUT
        with pytest.raises(RecordingError, match=r"/f: fsync failed \(Input/output error\)"):
            while time.monotonic() < deadline:          # until the thread has noted the failure
                sync.request()
                time.sleep(0.01)
        with pytest.raises(RecordingError, match="fsync failed"):
            sync.close()


def test_a_bag_writer_syncs_each_chunk_off_its_own_thread_and_its_close_on_it(tmp_path, monkeypatch):
    disk = _SlowDisk()
    monkeypatch.setattr(os, "fsync", disk)
    bag = BagWriter(tmp_path / "run.mcap", chunk_size=4096)   # fsync on, as the recorder writes
    topic = TopicMetadata("/text", "std_msgs/msg/String")
    bag.create_topic(topic, DefinitionSource().definition(topic.type))
    data = serialize_message(String(data="x" * 1000))
    for i in range(40):                                          # about ten chunks
        bag.write("/text", data, 1_000 + i, 1_000 + i)
    # at least one sync on the thread: requests made before it wakes are one sync
    assert disk.started.acquire(timeout=TIMEOUT)
    me = threading.get_ident()
    assert me not in disk.threads                                # the writer's thread never synced
    bag.close()
    assert disk.threads[-1] == me                                # close synced on it, at the end
    with open(tmp_path / "run.mcap", "rb") as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == 40
