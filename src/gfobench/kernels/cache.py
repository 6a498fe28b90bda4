"""Keeps numba's on-disk cache of the kernels consistent with their sources.

numba keys a cached function on its own file only: a kernel whose callee in another module
(cones.py, say, after a merge) changed would load stale machine code.  ``ensure_fresh``
drops every cached kernel of this package when the digest of its sources changes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

HERE = Path(__file__).parent
STAMP = "kernels-sources.sha1"


def sources_digest() -> str:
    """sha1 over the names and contents of this package's compiled modules."""
    h = hashlib.sha1()
    for f in sorted(HERE.glob("*.py")):
        text = f.read_bytes()
        if b"njit" in text or b"intrinsic" in text:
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


def compiled(path: Path = HERE / "__pycache__") -> bool:
    """True when numba's cache holds kernels compiled from the current sources."""
    try:
        return (path / STAMP).read_text() == sources_digest() and any(path.glob("*.nbi"))
    except OSError:
        return False
