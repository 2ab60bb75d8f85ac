"""Hashes of the package's code: the whole (the code part of every run key) and, per module, the
sources a compiled kernel of that module can see (the key of its on-disk numba cache).

numba caches each compiled function per source file, stamped with that file alone, and so
misses edits to the kernels it calls from other files: after an edit, a compiled caller in one
file would keep running an old kernel from another (a green suite against stale kernels).
:func:`closure_hash` therefore stamps a module's kernels with every module of the package it
can reach by its imports (:func:`module_closure`), so that a change recompiles exactly the
kernels that can see it (coopmanip.kernelcache puts that stamp into numba's cache).
:func:`source_hash`, over everything, is the code part of every run key
(coopmanip.experiments.resume).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
from pathlib import Path

from .provenance import dependency_versions

ROOT = Path(__file__).resolve().parent
PACKAGE = ROOT.name  # "coopmanip"

# the libraries whose versions change the machine code numba makes of the same source (among
# coopmanip.provenance.DEPENDENCIES)
COMPILER_DISTRIBUTIONS = ("numba", "llvmlite", "numpy")


def cache_root() -> Path:
    """``<cache home>/coopmanip`` (``$XDG_CACHE_HOME``, else ~/.cache): where what is derived
    from the code is kept (the import graph here, the kernels: coopmanip.kernelcache)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / PACKAGE


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """sha256 over the package's .py files and built-in YAML (paths and bytes), 16 hex."""
    h = hashlib.sha256()
    files = sorted(ROOT.rglob("*.py")) + sorted(ROOT.glob("**/*.yaml"))
    for f in files:
        h.update(f.relative_to(ROOT).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def module_name(path: Path) -> str:
    """A package file's dotted name (coopmanip/sim/compiled.py: coopmanip.sim.compiled)."""
    rel = path.resolve().relative_to(ROOT.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


@functools.lru_cache(maxsize=1)
def _modules() -> dict[str, Path]:
    """{dotted name: file} of every module of the package."""
    return {module_name(f): f for f in sorted(ROOT.rglob("*.py"))}


def _resolve(name: str, node: ast.ImportFrom | ast.Import, alias: ast.alias) -> set[str]:
    """The package's modules one import statement of module ``name`` names (``alias`` of it)."""
    mods = _modules()
    if isinstance(node, ast.Import):
        target = alias.name
        return {target} if target in mods else set()
    if node.level:
        is_pkg = mods[name].name == "__init__.py"
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        target = ".".join([*base, node.module] if node.module else base)
    else:
        target = node.module or ""
    out = {target} if target in mods else set()
    sub = f"{target}.{alias.name}"  # ``from pkg import module``
    if sub in mods:
        out.add(sub)
    return out


def _statements(tree: ast.AST) -> list[ast.stmt]:
    """Every statement of a parsed file, nested ones too (imports and decorated functions are
    statements: the expressions need no visit)."""
    out, todo = [], list(ast.iter_child_nodes(tree))
    while todo:
        node = todo.pop()
        if isinstance(node, ast.stmt):
            out.append(node)
            todo.extend(ast.iter_child_nodes(node))
        elif isinstance(node, ast.excepthandler | ast.match_case):
            todo.extend(ast.iter_child_nodes(node))
    return out


@functools.lru_cache(maxsize=1)
def import_graph() -> dict[str, frozenset[str]]:
    """{module: the package's modules it imports} (:func:`parse_import_graph`), kept under
    cache_root() by the whole package's :func:`source_hash` (parsing every file costs ~0.4 s,
    paid once per version of the sources, not once per process)."""
    path = cache_root() / "graphs" / f"{source_hash()}.json"
    try:
        raw = json.loads(path.read_text())
        return {m: frozenset(v) for m, v in raw.items()}
    except (OSError, ValueError, AttributeError):
        pass
    graph = parse_import_graph()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps({m: sorted(v) for m, v in graph.items()}))
        os.replace(tmp, path)
    except OSError:  # a read-only cache: parse in every process
        pass
    return graph


def parse_import_graph() -> dict[str, frozenset[str]]:
    """{module: the package's modules it imports} (static: every import statement in the file,
    in functions too), with the dynamic edges of type dispatch added: a module that imports a
    name some module overloads (``@overload(name)``, resolved by numba when it compiles the
    caller, e.g. coopmanip.control.compiled_law.law_kernel) also sees every module that
    imports the overloading module (the ones that can bind what the overload resolves to)."""
    mods = _modules()
    edges: dict[str, set[str]] = {m: set() for m in mods}
    imported_names: dict[str, set[tuple[str, str]]] = {m: set() for m in mods}
    overloads: dict[str, set[str]] = {}
    for m, f in mods.items():
        for node in _statements(ast.parse(f.read_bytes(), filename=str(f))):
            if isinstance(node, ast.Import | ast.ImportFrom):
                for alias in node.names:
                    targets = _resolve(m, node, alias)
                    edges[m] |= targets
                    # (a module imported as a whole: any of its names, "*")
                    imported_names[m] |= {
                        (t, "*" if t.endswith(f".{alias.name}") or t == alias.name else alias.name)
                        for t in targets
                    }
            elif isinstance(node, ast.FunctionDef):
                for d in node.decorator_list:
                    if (
                        isinstance(d, ast.Call)
                        and getattr(d.func, "id", getattr(d.func, "attr", "")) == "overload"
                        and d.args
                        and isinstance(d.args[0], ast.Name)
                    ):
                        overloads.setdefault(m, set()).add(d.args[0].id)
    for hub, names in overloads.items():
        binders = {m for m, e in edges.items() if hub in e}
        for m in mods:
            if any((hub, n) in imported_names[m] for n in (*names, "*")):
                edges[m] |= binders
    return {m: frozenset(e - {m}) for m, e in edges.items()}


def module_closure(name: str) -> frozenset[str]:
    """Module ``name`` and every module of the package it reaches through import_graph."""
    graph = import_graph()
    seen, todo = {name}, [name]
    while todo:
        for dep in graph.get(todo.pop(), ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return frozenset(seen)


@functools.lru_cache(maxsize=1)
def _digests() -> dict[str, str]:
    """{module: sha256 of its file's bytes}, read once per process."""
    return {m: hashlib.sha256(f.read_bytes()).hexdigest() for m, f in _modules().items()}


@functools.cache
def closure_hash(name: str) -> str:
    """sha256 (16 hex) over the sources of module_closure(name) (names and bytes) and the
    versions of COMPILER_DISTRIBUTIONS: the stamp of the module's compiled kernels."""
    h = hashlib.sha256()
    digests = _digests()
    for m in sorted(module_closure(name)):
        h.update(f"{m} {digests[m]}\n".encode())
    versions = dependency_versions()  # (one reading of the installed versions, cached)
    h.update("".join(f"{d} {versions[d]}\n" for d in COMPILER_DISTRIBUTIONS).encode())
    return h.hexdigest()[:16]
