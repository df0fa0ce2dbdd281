"""tcsim: railway transition curves designed by simulating the vehicle on them.

A library of plain, tested functions and small frozen dataclasses; no Hydra,
no Parquet, no printing. See docs/INTERFACES.md for the module contracts.

Numba cache: the hot kernels call kernels of other modules (the right-hand
side of tcsim.vehicle inlines tcsim.creep, tcsim.hertz, tcsim.track and
tcsim.contact), and numba's on-disk cache only notices edits of the caller's
own file. So in a source checkout the cache lives in
results/cache/numba/<hash of every tcsim/*.py>: any edit of the package
starts a fresh cache (one recompile) instead of running stale machine code.
An explicit NUMBA_CACHE_DIR is left alone.
"""
import hashlib as _hashlib
import os as _os
import sys as _sys
from pathlib import Path as _Path

__version__ = "0.1.0"


def source_hash(directory: _Path | str | None = None) -> str:
    """12 hex characters of sha256 over the names and contents of the *.py
    files of `directory` (default: this package)."""
    d = _Path(directory) if directory is not None else _Path(__file__).resolve().parent
    h = _hashlib.sha256()
    for p in sorted(d.glob("*.py")):
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def _set_numba_cache_dir() -> None:
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    pkg = _Path(__file__).resolve().parent
    repo = pkg.parent
    if not (repo / "pyproject.toml").exists():      # an installed copy: numba's default (files never edited)
        return
    _os.environ["NUMBA_CACHE_DIR"] = str(repo / "results" / "cache" / "numba" / source_hash(pkg))
    if "numba" in _sys.modules:                      # numba imported before tcsim: make it re-read its config
        from numba.core import config as _config
        _config.reload_config()


_set_numba_cache_dir()
