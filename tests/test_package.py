"""tcsim/__init__.py: the numba cache is keyed by the package's sources."""
from __future__ import annotations

import os
from pathlib import Path

import tcsim


def test_source_hash_follows_every_source_file(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    h0 = tcsim.source_hash(tmp_path)
    assert tcsim.source_hash(tmp_path) == h0 and len(h0) == 12
    (tmp_path / "b.py").write_text("y = 3\n")          # an edit of a callee's file, not the caller's
    h1 = tcsim.source_hash(tmp_path)
    assert h1 != h0
    (tmp_path / "notes.txt").write_text("not a source")
    assert tcsim.source_hash(tmp_path) == h1
    (tmp_path / "b.py").rename(tmp_path / "c.py")       # same content, another module
    assert tcsim.source_hash(tmp_path) != h1


def test_numba_cache_dir_is_keyed_by_the_sources():
    """In this checkout the numba cache lives under results/cache/numba/<hash>
    (unless NUMBA_CACHE_DIR was given), so editing any tcsim file starts a
    fresh cache instead of running kernels compiled from the old source."""
    import numba.core.config as cfg
    d = os.environ["NUMBA_CACHE_DIR"]
    assert cfg.CACHE_DIR == d
    pkg = Path(tcsim.__file__).resolve().parent
    if Path(d).parent == pkg.parent / "results" / "cache" / "numba":
        assert Path(d).name == tcsim.source_hash(pkg)
