"""The cache's size limit: least recently used entries go first; what it holds, listed."""

from __future__ import annotations

import os

import numpy as np
import pytest

from tamgen import cache


@pytest.fixture
def xdg(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv(cache.LIMIT_VARIABLE, raising=False)
    return tmp_path / "xdg" / "tamgen"


def _store(name: str, kib: int, used: float) -> None:
    path = cache.store(name, {"a": np.zeros(kib * 256, np.float32)})
    assert path is not None
    os.utime(path, (used, used))


def test_storing_evicts_the_least_recently_used_beyond_the_limit(xdg, monkeypatch):
    monkeypatch.setenv(cache.LIMIT_VARIABLE, "350KB")
    _store("surface-old", 100, 1000.0)
    _store("surface-mid", 100, 2000.0)
    _store("threshold-new", 100, 3000.0)
    assert cache.load("surface-old") is not None          # a hit marks it used now
    _store("surface-next", 100, 4000.0)                  # 400 KB > 350 KB: one must go
    names = {p.name[:-len(cache.SUFFIX)] for p in cache.data_entries()}
    assert names == {"surface-old", "threshold-new", "surface-next"}
    assert sum(p.stat().st_size for p in cache.data_entries()) <= 350 * 1024


def test_an_entry_larger_than_the_limit_is_not_kept_and_zero_is_no_limit(xdg, monkeypatch):
    monkeypatch.setenv(cache.LIMIT_VARIABLE, "50KB")
    assert cache.store("surface-big", {"a": np.zeros(100 * 256, np.float32)}) is None
    assert cache.data_entries() == []
    monkeypatch.setenv(cache.LIMIT_VARIABLE, "0")
    assert cache.size_limit() is None
    for k in range(3):
        _store(f"surface-{k}", 100, 1000.0 + k)
    assert len(cache.data_entries()) == 3


def test_the_default_limit_and_sizes(monkeypatch):
    monkeypatch.delenv(cache.LIMIT_VARIABLE, raising=False)
    assert cache.size_limit() == cache.DEFAULT_LIMIT == 2 * 1024**3
    assert cache.parse_size("500MB") == 500 * 1024**2
    assert cache.parse_size("1.5g") == int(1.5 * 1024**3)
    # The rule TAMGEN_MEMORY_LIMIT reads sizes by, and its words for none.
    assert cache.parse_size("2GiB") == 2 * 1024**3 and cache.parse_size("4 G") == 4 * 1024**3
    # The forms the cache's own parser took before the rule was shared.
    assert cache.parse_size("1e9") == 10**9 and cache.parse_size(".5G") == 512 * 1024**2
    for off in ("0", "off", "None"):
        monkeypatch.setenv(cache.LIMIT_VARIABLE, off)
        assert cache.parse_size(off) == 0 and cache.size_limit() is None
    for bad in ("lots", "-1G", "5XB", "nan", "1e9G", "1e999", "1e-3", "."):
        with pytest.raises(ValueError, match="500MB"):
            cache.parse_size(bad)
    monkeypatch.setenv(cache.LIMIT_VARIABLE, "lots")
    assert cache.size_limit() == cache.DEFAULT_LIMIT      # a render never fails on it


def test_cache_shows_what_it_holds_by_kind_and_lists_entries(xdg, monkeypatch, capsys):
    from tamgen.cli import main

    _store("surface-aaa", 10, 1000.0)
    _store("threshold-bbb", 20, 2000.0)
    with pytest.raises(SystemExit) as exit_:
        main(["cache"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert "2 entries" in out and "limit 2.0 GB" in out
    assert "surface maps: 1 file" in out and "threshold maps: 1 file" in out
    with pytest.raises(SystemExit) as exit_:
        main(["cache", "list", "-q"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.split() == ["threshold-bbb.npz", "surface-aaa.npz"]
    monkeypatch.setenv(cache.LIMIT_VARIABLE, "huge")
    with pytest.raises(SystemExit) as exit_:
        main(["cache", "info"])
    assert exit_.value.code == 0
    err = capsys.readouterr().err
    assert "TAMGEN_CACHE_LIMIT" in err and "default" in err and len(err.splitlines()) == 1
