"""numba's on-disk cache keyed per module on the sources it can see (coopmanip.codehash,
coopmanip.kernelcache): the import closure holds every callee, an edit recompiles exactly the
kernels that can see it (numba's own per-file stamp, run beside it, shows the stale kernel this
prevents), and the whole-package hash is the run keys' code part."""

import inspect
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

import coopmanip
from coopmanip import codehash, kernelcache
from coopmanip.codehash import module_closure, source_hash


def _env(tmp_path, **extra):
    # (and numba's default optimisation: at NUMBA_OPT=0, as tools/mutants.py runs these tests,
    # numba does not save a kernel that calls another, so the probes' caller is never cached)
    drop = {"NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES", kernelcache.ENV_HOME,
            kernelcache.ENV_PACK, "NUMBA_OPT"}  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    env.update(extra)
    return env


def _dispatchers(module):
    return [v for v in vars(module).values() if isinstance(v, CPUDispatcher)
            and v.py_func.__module__ == module.__name__]  # fmt: skip


def _callees(dispatcher):
    """The compiled functions a kernel names (its globals, attributes of modules included)."""
    glb = dispatcher.py_func.__globals__
    codes, out = [dispatcher.py_func.__code__], []
    while codes:
        c = codes.pop()
        codes.extend(k for k in c.co_consts if inspect.iscode(k))
        for name in c.co_names:
            v = glb.get(name)
            if isinstance(v, CPUDispatcher):
                out.append(v)
            elif inspect.ismodule(v):
                out.extend(a for a in vars(v).values() if isinstance(a, CPUDispatcher)
                           and a.py_func.__name__ in c.co_names)  # fmt: skip
    return out


def test_every_kernel_sees_the_modules_of_the_kernels_it_calls():
    import importlib

    checked = 0
    for name in sorted(codehash.import_graph()):
        module = importlib.import_module(name)
        closure = module_closure(name)
        for d in _dispatchers(module):
            for callee in _callees(d):
                assert callee.py_func.__module__ in closure, (name, d, callee)
                checked += 1
    assert checked >= 100  # (the loop alone calls dozens)


def test_the_loop_sees_every_law_kernel_the_type_dispatch_can_resolve():
    """law_kernel is resolved from the parameter record's type at compile time (an overload):
    the compiled loop must see every module that binds a kernel to a record."""
    from coopmanip.control import compiled_law
    from coopmanip.control.registry import CONTROLLER_KINDS  # (imports every kind: binds)

    assert CONTROLLER_KINDS
    hub = "coopmanip.control.compiled_law"
    binders = {m for m, edges in codehash.import_graph().items() if hub in edges}
    loop = module_closure("coopmanip.sim.compiled")
    assert binders <= loop and len(binders) >= 5
    # and every kernel bound so far (the laws the suite's session has built) is among them
    for kernel in compiled_law._KERNELS.values():
        if kernel.py_func.__module__.startswith("coopmanip."):  # (not a test's own)
            assert kernel.py_func.__module__ in loop


def test_a_leaf_module_sees_only_itself():
    assert module_closure("coopmanip.rotations") == {"coopmanip.rotations"}
    assert "coopmanip.sim.compiled" not in module_closure("coopmanip.control.allocation.qp")


PROBES = {
    "_probe_callee.py": "from numba import njit\n\n\n@njit(cache=True)\ndef value():\n"
    "    return 1.0\n",
    "_probe_caller.py": "from numba import njit\n\nfrom ._probe_callee import value\n\n\n"
    "@njit(cache=True)\ndef call():\n    return value() + 1.0\n",
    "_probe_other.py": "from numba import njit\n\n\n@njit(cache=True)\ndef other():\n"
    "    return 3.0\n",
}
RUN = (
    "import coopmanip, sys\n"
    "{prelude}"
    "from coopmanip._probe_caller import call\n"
    "from coopmanip._probe_other import other\n"
    "print(call(), other(), sum(call.stats.cache_hits.values()),"
    " sum(other.stats.cache_hits.values()), coopmanip.__file__.startswith(sys.argv[1]))\n"
)


def _copy_with_probes(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(Path(coopmanip.__file__).parent, src / "coopmanip",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nb?", "_kernels"))  # fmt: skip
    for name, text in PROBES.items():
        (src / "coopmanip" / name).write_text(text)
    return src


def _run(src, env, prelude=""):
    out = subprocess.run([sys.executable, "-c", RUN.format(prelude=prelude), str(src)],
                         env={**env, "PYTHONPATH": str(src)}, capture_output=True, text=True,
                         timeout=300, cwd=src)  # fmt: skip
    assert out.returncode == 0, out.stderr
    call, other, hits_call, hits_other, ours = out.stdout.split()
    assert ours == "True"
    return float(call), float(other), int(hits_call), int(hits_other)


def test_an_edit_recompiles_its_dependents_and_nothing_else(tmp_path):
    src = _copy_with_probes(tmp_path)
    env = _env(tmp_path)
    assert _run(src, env) == (2.0, 3.0, 0, 0)  # compiled
    assert _run(src, env) == (2.0, 3.0, 1, 1)  # both from the disk cache
    callee = src / "coopmanip" / "_probe_callee.py"
    callee.write_text(callee.read_text().replace("return 1.0", "return 5.0"))
    # the caller sees the edit of the module it imports; the unrelated kernel is not recompiled
    assert _run(src, env) == (6.0, 3.0, 0, 1)
    assert _run(src, env) == (6.0, 3.0, 1, 1)
    # and back: the first version's kernels are still there (a key per version, not a stamp)
    callee.write_text(callee.read_text().replace("return 5.0", "return 1.0"))
    assert _run(src, env) == (2.0, 3.0, 1, 1)


PACK = (
    "import sys\nfrom pathlib import Path\nfrom coopmanip.kernelcache import build_pack\n"
    "print(' '.join(build_pack(Path(sys.argv[1]), Path(sys.argv[2]))))\n"
)


def test_a_shipped_pack_is_loaded_not_compiled_and_never_serves_other_sources(tmp_path):
    """A wheel's kernel pack (kernelcache.seed, tools/kernel_pack.py): an empty cache beside a
    pack of the same sources loads every kernel from it (numba's hit counters: nothing compiled);
    after an edit of the callee, the pack's caller is not used (it compiles and returns the
    edited value) while the unrelated kernel still comes from the pack."""
    src = _copy_with_probes(tmp_path)
    built = tmp_path / "built"
    assert _run(src, _env(tmp_path, COOPMANIP_KERNEL_CACHE=str(built))) == (2.0, 3.0, 0, 0)
    pack = src / "coopmanip" / kernelcache.PACK_NAME  # (where a wheel has it)
    out = subprocess.run([sys.executable, "-c", PACK, str(pack), str(built)],
                         env={**_env(tmp_path), "PYTHONPATH": str(src)}, capture_output=True,
                         text=True, check=True, timeout=120).stdout.split()  # fmt: skip
    assert {"coopmanip._probe_caller", "coopmanip._probe_other"} <= set(out)
    fresh = tmp_path / "fresh"
    assert _run(src, _env(tmp_path, COOPMANIP_KERNEL_CACHE=str(fresh))) == (2.0, 3.0, 1, 1)
    assert (fresh / "coopmanip._probe_caller").is_dir()  # (seeded: the cache's own copy)
    callee = src / "coopmanip" / "_probe_callee.py"
    callee.write_text(callee.read_text().replace("return 1.0", "return 5.0"))
    other = _env(tmp_path, COOPMANIP_KERNEL_CACHE=str(tmp_path / "other"))
    assert _run(src, other) == (6.0, 3.0, 0, 1)


def test_numbas_own_stamp_would_run_the_stale_callee(tmp_path):
    """The trap this module closes, shown: numba's per-file stamp alone (its own locators in
    force, NUMBA_CACHE_DIR given) keeps the caller's old code after the callee's file changed."""
    src = _copy_with_probes(tmp_path)
    numba_only = ",".join(kernelcache.NUMBA_DEFAULT_LOCATORS)
    env = _env(tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "plain"))
    prelude = f"import numba.core.config as c\nc.CACHE_LOCATOR_CLASSES = {numba_only!r}\n"
    assert _run(src, env, prelude)[0] == 2.0
    callee = src / "coopmanip" / "_probe_callee.py"
    callee.write_text(callee.read_text().replace("return 1.0", "return 5.0"))
    call, _, hits, _ = _run(src, env, prelude)
    assert (call, hits) == (2.0, 1)  # stale: the caller's cached code, the callee unseen
    assert _run(src, env)[0] == 6.0  # (the closure locator, same copy: fresh)


def test_importing_coopmanip_puts_the_closure_locator_first(tmp_path):
    code = (
        "import os, coopmanip\n"
        "print(os.environ['NUMBA_CACHE_LOCATOR_CLASSES'].split(',')[0])\n"
        "print(os.environ['NUMBA_CACHE_DIR'])\n"
        "from coopmanip import rotations\n"
        "print(rotations.quat_to_matrix._cache._cache_path)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), capture_output=True,
                         text=True, check=True, timeout=120).stdout.split()  # fmt: skip
    home = tmp_path / "xdg" / "coopmanip" / "kernels"
    assert out[0] == "coopmanip.kernelcache.ClosureLocator"
    assert out[1] == str(home / "outside" / source_hash())
    rotations = "coopmanip.rotations"
    assert out[2] == str(home / rotations / codehash.closure_hash(rotations))


def test_numba_imported_first_or_a_cache_dir_given_still_keys_the_package(tmp_path):
    env = _env(tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "mine"),
               COOPMANIP_KERNEL_CACHE=str(tmp_path / "kernels"))  # fmt: skip
    code = (
        "import numba, os, coopmanip\n"
        "from coopmanip import rotations\n"
        "print(os.environ['NUMBA_CACHE_DIR'], rotations.quat_to_matrix._cache._cache_path)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()  # fmt: skip
    assert out[0] == str(tmp_path / "mine")  # (the user's, left alone: kernels outside the package)
    assert out[1].startswith(str(tmp_path / "kernels" / "coopmanip.rotations"))


@pytest.mark.parametrize("edit", ["callee", "unrelated"])
def test_the_closure_hash_moves_with_exactly_the_closure(tmp_path, edit):
    src = _copy_with_probes(tmp_path)
    code = (
        "from coopmanip import codehash as c\n"
        "print(c.closure_hash('coopmanip._probe_caller'), c.closure_hash('coopmanip._probe_other'))"
    )

    def hashes():
        env = {**_env(tmp_path), "PYTHONPATH": str(src)}
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True, timeout=120).stdout.split()  # fmt: skip

    before = hashes()
    f = src / "coopmanip" / ("_probe_callee.py" if edit == "callee" else "_probe_other.py")
    f.write_text(f.read_text() + "# an edit\n")
    after = hashes()
    if edit == "callee":
        assert after[0] != before[0] and after[1] == before[1]
    else:
        assert after[0] == before[0] and after[1] != before[1]


def test_the_hash_is_the_run_keys_code_part():
    from coopmanip.experiments.resume import code_version
    from coopmanip.provenance import versions_hash

    assert code_version() == f"{source_hash()}-{versions_hash()}" and len(source_hash()) == 16


def test_a_compile_is_announced_and_a_cached_run_is_silent(tmp_path):
    """The first run of a version compiles for minutes: the command line says so (cli.main
    announces through kernelcache.announce_compiles); a run from the cache says nothing."""
    src = _copy_with_probes(tmp_path)
    code = (
        "import sys\n"
        "from coopmanip.kernelcache import announce_compiles\n"
        "announce_compiles(lambda s: print('said:', s))\n"
        "from coopmanip._probe_caller import call\n"
        "print(call())\n"
    )
    env = {**_env(tmp_path), "PYTHONPATH": str(src)}

    def said():
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True, timeout=300).stdout  # fmt: skip
        return [line for line in out.splitlines() if line.startswith("said:")]

    first = said()
    assert len(first) == 2 and "compiling the kernels" in first[0]
    assert "compiled 2 kernel(s)" in first[1]  # (the caller and its callee)
    assert said() == []


@pytest.mark.parametrize(
    "use",
    ["from ._probe_hub import thing", "from . import _probe_hub", "import coopmanip._probe_hub"],
)
def test_a_type_dispatch_is_an_import_of_every_module_that_can_bind_it(tmp_path, use):
    """A module calling an overloaded name (by name, or through its module) sees every module
    that imports the overloading one: numba resolves the overload when it compiles the caller,
    from what those modules bound."""
    src = _copy_with_probes(tmp_path)
    pkg = src / "coopmanip"
    (pkg / "_probe_hub.py").write_text(
        "from numba.extending import overload\n\n\ndef thing():\n    pass\n\n\n"
        "@overload(thing)\ndef _thing():\n    return lambda: 1.0\n"
    )
    (pkg / "_probe_binder.py").write_text("from ._probe_hub import thing\n")
    (pkg / "_probe_user.py").write_text(f"{use}\n")
    code = (
        "from coopmanip import codehash as c\n"
        "print(sorted(c.module_closure('coopmanip._probe_user')))\n"
        "print(sorted(c.module_closure('coopmanip._probe_other')))\n"
    )
    env = {**_env(tmp_path), "PYTHONPATH": str(src)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=120).stdout.splitlines()  # fmt: skip
    assert "'coopmanip._probe_binder'" in out[0] and "'coopmanip._probe_hub'" in out[0]
    assert out[1] == "['coopmanip._probe_other']"


def test_the_compile_timer_runs_a_command_and_reports_its_compile_time():
    """tools/compile_times.py (docs/speed.md's breakdown of a cold run) around a command."""
    tool = Path(__file__).resolve().parent.parent / "tools" / "compile_times.py"
    out = subprocess.run([sys.executable, str(tool), "--version"], capture_output=True,
                         text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0 and out.stdout.startswith("coopmanip ")
    assert "wall" in out.stderr and "inside numba's compile" in out.stderr


RACE = (
    "import coopmanip, sys\nfrom coopmanip._probe_sigs import twice\n"
    "print(twice(3), sum(twice.stats.cache_misses.values()),"
    " coopmanip.__file__.startswith(sys.argv[1]))\n"
)


def test_processes_that_need_one_kernel_at_once_compile_it_once(tmp_path):
    """Two processes started together on an empty cache, each needing the same kernel for the
    same signature (its compile takes over 1 s: SIGS): one compiles it, the other waits on
    kernelcache.compile_lock and loads it (numba's miss counters: one compile between them,
    where each would compile it)."""
    src = _copy_with_probes(tmp_path)
    (src / "coopmanip" / "_probe_sigs.py").write_text(SIGS)
    env = {**_env(tmp_path, COOPMANIP_KERNEL_CACHE=str(tmp_path / "k")), "PYTHONPATH": str(src)}
    procs = [subprocess.Popen([sys.executable, "-c", RACE, str(src)], env=env, cwd=src,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]  # fmt: skip
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    rows = [o.split() for o, _ in outs]
    assert [r[0] for r in rows] == ["6", "6"] and all(r[2] == "True" for r in rows)
    assert sorted(int(r[1]) for r in rows) == [0, 1]


def test_the_compile_lock_is_reentrant_and_gives_up_after_its_wait(tmp_path):
    import fcntl
    import time

    path = tmp_path / "k.lock"
    with kernelcache.compile_lock(path) as outer, kernelcache.compile_lock(path) as inner:
        assert outer and inner  # (a kernel whose compile needs itself: recursion)
    fd = os.open(path, os.O_RDWR)  # another holder (its own open file: as another process)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        t0 = time.monotonic()
        with kernelcache.compile_lock(path, wait_s=0.3) as got:
            waited = time.monotonic() - t0
        assert not got and 0.3 <= waited < 5.0
    finally:
        os.close(fd)
    with kernelcache.compile_lock(path, wait_s=0.3) as got:
        assert got


SIGS = (  # (a probe kernel whose compile takes over a second: its typing sleeps)
    "import time\nfrom numba import njit\nfrom numba.extending import overload\n\n\n"
    "def slow():\n    pass\n\n\n@overload(slow)\ndef _slow():\n    time.sleep(1.0)\n"
    "    return lambda: 0\n\n\n@njit(cache=True)\ndef twice(x):\n    return x + x + slow()\n"
)
SAVE = (  # (numba's index write made slow: two saves at once would both read it empty)
    "import sys, time, coopmanip\nimport numba.core.caching as c\n"
    "plain = c.IndexDataCacheFile._save_index\n"
    "c.IndexDataCacheFile._save_index = lambda s, o: (time.sleep(1.5), plain(s, o))\n"
    "from coopmanip._probe_sigs import twice\n"
    "print(twice(int(sys.argv[1]) if sys.argv[1] == '3' else float(sys.argv[1])))\n"
)
BOTH = (
    "from coopmanip._probe_sigs import twice\n"
    "print(twice(3), twice(1.5), sum(twice.stats.cache_hits.values()),"
    " sum(twice.stats.cache_misses.values()))\n"
)


def test_two_signatures_saved_at_once_keep_their_own_entries(tmp_path):
    """Two processes compile one kernel for two signatures at once and save them together
    (numba's index write slowed to widen the window): the kernel's index lock keeps both
    entries, each naming its own code, where both took the same data file and one signature
    then ran the other's code (a third process loads both from the cache and gets each right)."""
    src = _copy_with_probes(tmp_path)
    (src / "coopmanip" / "_probe_sigs.py").write_text(SIGS)
    env = {**_env(tmp_path, COOPMANIP_KERNEL_CACHE=str(tmp_path / "k")), "PYTHONPATH": str(src)}
    procs = [subprocess.Popen([sys.executable, "-c", SAVE, x], env=env, cwd=src,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for x in ("3", "1.5")]  # fmt: skip
    outs = [p.communicate(timeout=300) for p in procs]
    assert [o.strip() for o, _ in outs] == ["6", "3.0"], [e for _, e in outs]
    both = subprocess.run([sys.executable, "-c", BOTH], env=env, cwd=src, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert both.stdout.split() == ["6", "3.0", "2", "0"], both.stdout + both.stderr
