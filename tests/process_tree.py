"""Processes from /proc: whether one runs, and the live descendants of one; for conftest and the tests."""
import os
from pathlib import Path


def running(pid) -> bool:
    """True while process ``pid`` exists and is not a zombie (exited, its status not collected)."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] != 'Z'
    except OSError:
        return False


def process_name(pid):
    """The kernel's name of process ``pid`` (``/proc/PID/comm``: a forked node's is its node's), or
    None once it is gone."""
    try:
        return Path(f'/proc/{pid}/comm').read_text().strip()
    except OSError:
        return None


def live_children(pid):
    """(pid, command line) of the live (not zombie) descendants of process ``pid``, from /proc."""
    found, todo = [], [pid]
    while todo:
        parent = todo.pop()
        try:
            tasks = os.listdir(f'/proc/{parent}/task')
        except OSError:
            continue
        for tid in tasks:
            try:
                children = Path(f'/proc/{parent}/task/{tid}/children').read_text().split()
            except OSError:
                continue
            for child in map(int, children):
                todo.append(child)
                try:
                    cmdline = Path(f'/proc/{child}/cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
                except OSError:
                    continue   # gone meanwhile
                if running(child):
                    found.append((child, cmdline.strip()))
    return found
