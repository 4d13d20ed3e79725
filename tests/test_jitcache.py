"""Numba's cache directory follows the jitted sources (bearstudy.jitcache): an edit of laws.py
alone, which Numba's own cache does not see in the RHS that inlines it, compiles afresh."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from bearstudy import jitcache


@pytest.fixture()
def tree(tmp_path, monkeypatch):
    """A copy of the jitted sources that the module hashes instead of the package's."""
    for name in jitcache.JITTED:
        shutil.copy2(jitcache._HERE / name, tmp_path / name)
    monkeypatch.setattr(jitcache, "_HERE", tmp_path)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    return tmp_path


def test_an_edit_of_any_jitted_module_moves_the_cache_and_the_old_one_goes(tree):
    first = jitcache.cache_dir()
    assert first.is_dir() and first.parent == tree / "__pycache__"
    assert jitcache.cache_dir() == first  # unchanged sources: the same directory, kept
    for name in ("laws.py", "elementary.py", "kernels.py"):
        (tree / name).write_text((tree / name).read_text() + "\n# an edit\n")
        moved = jitcache.cache_dir()
        assert moved != first and moved.is_dir()
        assert not first.exists()  # the stale code is removed, not left to pile up
        first = moved


def test_a_users_numba_cache_dir_is_kept_as_the_root(tree, tmp_path_factory, monkeypatch):
    root = tmp_path_factory.mktemp("user_cache")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(root))
    target = jitcache.cache_dir()
    assert target.parent == root and target.name == f"bearstudy-{jitcache.source_hash()}"


def test_the_kernels_are_cached_in_that_directory():
    from numba.core import config

    from bearstudy import kernels as K

    assert Path(config.CACHE_DIR) == jitcache.CACHE_DIR
    assert jitcache.CACHE_DIR.name.endswith(jitcache.source_hash())
    assert Path(K.rhs._cache._cache_path).is_relative_to(jitcache.CACHE_DIR)
    assert any(jitcache.CACHE_DIR.rglob("kernels.rhs-*.nbi"))
