"""Keeps numba's on-disk cache of the kernels consistent with their sources.

numba keys a cached function on its own file only: a kernel whose callee in another module
(cones.py, say, after a merge) changed would load stale machine code.  ``ensure_fresh``
drops every cached kernel of this package when the digest of its sources changes.
"""

from __future__ import annotations

import ast
import hashlib
import logging
from contextlib import contextmanager
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
STAMP = "kernels-sources.sha1"


def sources_digest() -> str:
    """sha1 over the names and contents of this package's compiled modules (not this one:
    it only names them)."""
    h = hashlib.sha1()
    for f in sorted(HERE.glob("*.py")):
        text = f.read_bytes()
        if f.name != "cache.py" and (b"njit" in text or b"intrinsic" in text):
            h.update(f.name.encode())
            h.update(text)
    return h.hexdigest()


def ensure_fresh(dispatcher) -> bool:
    """Delete the cache files next to ``dispatcher``'s if the sources changed since they
    were written; True if it deleted them.  Call before any kernel is loaded."""
    cache = getattr(dispatcher, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    return False if path is None else ensure_fresh_dir(Path(path))


def ensure_fresh_dir(path: Path = HERE / "__pycache__") -> bool:
    """``ensure_fresh`` for numba's default cache directory of this package (where
    ``cache=True`` writes for a writable install); run when the package is imported."""
    digest = sources_digest()
    stamp = path / STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for f in list(path.glob("*.nbi")) + list(path.glob("*.nbc")):
            f.unlink(missing_ok=True)
        path.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True


# --- the first use: say so before numba compiles, with the expected duration ------------

log = logging.getLogger("gfobench")
ROOT = HERE.parent  # the gfobench package
#: rough compile seconds of each kernel module on one idle core of this project's 2-core
#: machine (its own functions; shared callees counted once, in their own module; measured
#: as CPU time on a fresh cache: maxdet-kkt's modules ~45 s, liu-li's ~25 s)
#: one entry per compiled module of this package (dual_start: not measured, the default)
COMPILE_S = {"nullspace": 14.0, "ascent": 6.0, "rank": 3.0, "kkt": 30.0, "kkt_dual": 5.0,
             "farkas": 4.0, "bhm": 12.0, "bhm_full": 6.0, "bhm_gaps": 4.0, "claims": 3.0,
             "control": 45.0, "grasp": 3.0, "cones": 2.0, "dense": 2.0, "shifted": 2.0,
             "units": 1.0, "clock": 0.5, "dual_start": 2.0,
             "kkt_work": 0.5, "kkt_step": 0.5}  # (inlined into kkt.solve: their time is kkt's)
_state: dict = {"told": False, "expect": None}


def _module_file(module: str) -> Path | None:
    parts = module.split(".")[1:]
    for f in (ROOT.joinpath(*parts).with_suffix(".py"), ROOT.joinpath(*parts, "__init__.py")):
        if f.is_file():
            return f
    return None


def kernel_modules(module: str) -> list[str]:
    """The kernel modules (short names) that ``module`` imports, directly or not (from the
    sources, nothing imported)."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        m = todo.pop()
        f = None if m in seen else _module_file(m)
        seen.add(m)
        if f is None:
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            todo += [n for n in names if n.startswith("gfobench.") and n not in seen]
    return sorted({m.split(".")[2] for m in seen if m.startswith("gfobench.kernels.")
                   and _module_file(m) is not None} - {"cache", "__init__"})


def cache_dir(py_file: Path) -> Path | None:
    """Where numba keeps the cached machine code of ``py_file``'s kernels."""
    from numba.core.caching import CacheImpl

    locators: list[Any] = list(CacheImpl._locator_classes)
    for locator in locators:
        try:
            loc = locator.from_function(_probe, str(py_file))
        except Exception:  # noqa: BLE001 - a locator that does not apply
            loc = None
        if loc is not None:
            return Path(loc.get_cache_path())
    return None


def _probe() -> None:  # a function for numba's cache locators (only its line number is read)
    pass


def uncached(modules: list[str]) -> list[str]:
    """Those of the kernel ``modules`` with no cached machine code from the current sources."""
    out = []
    for m in modules:
        d = cache_dir(HERE / f"{m}.py")
        fresh = d is not None and (d / STAMP).is_file() and (d / STAMP).read_text() == (
            sources_digest())
        if not (fresh and any(d.glob(f"{m}.*.nbi"))):  # type: ignore[union-attr]
            out.append(m)
    return out


def expected_compile_s(modules: list[str]) -> float:
    return sum(COMPILE_S.get(m, 2.0) for m in uncached(modules))


@contextmanager
def expecting(what: str, modules: list[str]):
    """Within: a compile is announced as ``what``'s, with the time of ``modules``."""
    old = _state["expect"]
    _state["expect"] = (what, modules)
    try:
        yield
    finally:
        _state["expect"] = old


def announce(what: str, seconds: float) -> None:
    """The first-use notice (a log line, once per process)."""
    if _state["told"]:
        return
    _state["told"] = True
    log.warning("compiling the numba kernels for %s (first use after an install or update): "
                "about %s on an idle core, then cached; `gfobench warmup` compiles every "
                "algorithm ahead",
                what, _duration(seconds))


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _notice_class():
    from numba.core.event import Listener

    class Notice(Listener):
        """A numba event listener: the notice before the first compile of this process."""

        def on_start(self, event) -> None:
            _on_compile()

        def on_end(self, event) -> None:
            pass

    return Notice


def _on_compile() -> None:
    if not _state["told"]:
        what, modules = _state["expect"] or ("gfobench", sorted(COMPILE_S))
        announce(what, max(expected_compile_s(modules), 5.0))


def install_notice() -> None:
    """Announce the first compile (call before any kernel module is imported)."""
    from numba.core import event

    if _state.get("installed"):
        return
    _state["installed"] = True
    event.register("numba:compile", _notice_class()())
