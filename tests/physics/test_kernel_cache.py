"""physics.kernel_cache: the guarded numba disk cache, checked in real processes against what the
functions compute when compiled afresh (the independent truth: numba without any cache).

The race test forces the interleaving that breaks numba's own cache (the module docstring's
item 1) inside the save, and the callee test the stale entry of item 2; both fail with
``numba.njit(cache=True)`` in place of ``kernel``.
"""
from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba

from ersfd_rig.physics import kernel_cache

PACKAGE = Path(kernel_cache.__file__).resolve().parent.parent

DECORATOR = """\
from pathlib import Path
from ersfd_rig.physics.kernel_cache import guarded_kernel_decorator
kernel = guarded_kernel_decorator([Path(__file__).parent])
"""

KERNEL = """\
from kern import kernel

@kernel
def f(x):
    return x * 2 + 1
"""

# The savers' steps in the order that breaks an unguarded cache: both read the empty index, the
# first writes its index, the second its index and data file (both named number 1), the first its
# data file last, so the index names the second's signature and the file holds the first's code.
# Every wait ends at a deadline (WAIT s) or as soon as the other process is seen blocked on a
# lock of a file in the cache directory (a "->" line of /proc/locks): under the guard the one that
# took the lock would wait in vain for the other, which cannot start its save until the first has
# finished, and then reads an index that holds the first's entry. Without a guard nobody blocks,
# so the forced interleaving is as strict as with the deadline alone.
SAVER = """\
import os, sys, time
import numba.core.caching as caching
role = sys.argv[1]
other = "second" if role == "first" else "first"
WAIT = 3.0
def mark(name):
    open(name, "w").close()
def someone_blocked_on(directory):
    inodes = {str(os.stat(os.path.join(directory, f)).st_ino) for f in os.listdir(directory)}
    with open("/proc/locks") as locks:
        return any(line.split()[1] == "->" and line.split()[6].rsplit(":", 1)[1] in inodes for line in locks)
def wait(name, directory):
    deadline = time.monotonic() + WAIT
    while not os.path.exists(name) and time.monotonic() < deadline and not someone_blocked_on(directory):
        time.sleep(0.01)
def save(self, key, data):
    overloads = self._load_index()
    mark(role + "_read")
    wait(other + "_read", self._cache_path)
    if role == "second":
        wait("first_wrote_index", self._cache_path)
    overloads[key] = self._data_name(1 + len(overloads))
    self._save_index(overloads)
    if role == "first":
        mark("first_wrote_index")
        wait("second_done", self._cache_path)
    self._save_data(overloads[key], data)
    mark(role + "_done")
caching.IndexDataCacheFile.save = save
import module
print(module.f(3) if role == "first" else module.f(3.5))
"""

LOADER = """\
import module
print(module.f(3), module.f(3.5), sorted(str(s) for s in module.f.stats.cache_hits),
      sum(module.f.stats.cache_misses.values()))
"""


def _run(cwd: Path, *args: str, background: bool = False):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(cwd), os.environ.get("PYTHONPATH", "")]))
    command = [sys.executable, *args]
    if background:
        return subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def _package(tmp_path: Path, **files: str) -> Path:
    (tmp_path / "kern.py").write_text(DECORATOR)
    for name, text in files.items():
        (tmp_path / name).write_text(textwrap.dedent(text))
    return tmp_path


def test_two_processes_saving_two_signatures_at_once_leave_each_its_own_machine_code(tmp_path):
    cwd = _package(tmp_path, **{"module.py": KERNEL, "saver.py": SAVER, "loader.py": LOADER})
    first = _run(cwd, "saver.py", "first", background=True)
    second = _run(cwd, "saver.py", "second", background=True)
    outputs = [p.communicate(timeout=120) for p in (first, second)]
    assert [p.returncode for p in (first, second)] == [0, 0], [err for _, err in outputs]
    assert [out.strip() for out, _ in outputs] == ["7", "8.0"]
    # a third process loads both from the cache (hits, no compile) and gets each one's own result
    assert _run(cwd, "loader.py") == "7 8.0 ['(float64,)', '(int64,)'] 0"


def test_an_edit_of_a_callee_in_another_file_compiles_the_caller_again(tmp_path):
    cwd = _package(tmp_path, **{
        "callee.py": "from kern import kernel\n\n@kernel\ndef h():\n    return 1\n",
        "caller.py": "from kern import kernel\nfrom callee import h\n\n@kernel\ndef g():\n    return h() * 10\n",
    })
    probe = "import caller; print(caller.g(), sum(caller.g.stats.cache_hits.values()))"
    assert _run(cwd, "-c", probe) == "10 0"
    assert _run(cwd, "-c", probe) == "10 1"          # unchanged sources: loaded from the cache
    (cwd / "callee.py").write_text("from kern import kernel\n\n@kernel\ndef h():\n    return 2\n")
    assert _run(cwd, "-c", probe) == "20 0"          # caller.py untouched: the callee's edit alone is a miss


def test_the_digest_follows_every_kernel_source_and_nothing_else(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "notes.txt").write_text("not a source\n")
    before = kernel_cache.sources_digest([tmp_path])
    (tmp_path / "notes.txt").write_text("changed\n")
    assert kernel_cache.sources_digest([tmp_path]) == before
    (tmp_path / "a.py").write_text("x = 2\n")
    assert kernel_cache.sources_digest([tmp_path]) != before
    assert all(Path(p).exists() for p in kernel_cache.KERNEL_SOURCES)


def _kernel_modules() -> list[Path]:
    return [p for p in PACKAGE.rglob("*.py") if "numba" in p.read_text(encoding="utf-8") and p.name != "kernel_cache.py"]


def test_no_kernel_of_the_package_uses_numbas_own_cache():
    """Every cached kernel goes through physics.kernel_cache (``cache=True`` on a plain njit would
    bring back both hazards), and every module that defines kernels is among the digest's sources."""
    sources = [Path(p) for p in kernel_cache.KERNEL_SOURCES]
    for path in _kernel_modules():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.keyword) and node.arg == "cache":
                raise AssertionError(f"{path.relative_to(PACKAGE)}:{node.value.lineno}: cache= on a numba decorator")
        if "@kernel" in path.read_text(encoding="utf-8"):
            assert any(path == s or s in path.parents for s in sources), path


def test_the_project_kernels_carry_the_guarded_cache():
    from ersfd_rig.analysis import _order_tracking_kernels
    from ersfd_rig.physics import _integrator_kernels, oil_film, ring

    dispatchers = [v for m in (_integrator_kernels, oil_film, ring, _order_tracking_kernels)
                   for v in vars(m).values() if isinstance(v, numba.core.registry.CPUDispatcher)]
    assert len(dispatchers) >= 20
    assert all(isinstance(d._cache, kernel_cache.GuardedFunctionCache) for d in dispatchers)
