"""Shared fixtures: small generated packs, made once per session with fixed seeds."""

from __future__ import annotations

import pytest

import tamgen

# Small enough to generate in a fraction of a second, large enough to have
# four real levels and cross-hatching.
SMALL = {"size": 64, "min_size": 8, "candidates": 48}


def small_pack(preset: str = "pencil", seed: int = 3, **overrides):
    return tamgen.generate(preset, seed=seed, overrides={**SMALL, **overrides})


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Every test caches into its own folder, never the user's ~/.cache/tamgen."""
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session", params=["pencil", "ink", "crosshatch"])
def any_small_pack(request):
    return small_pack(request.param)


@pytest.fixture(scope="session")
def pencil_small():
    return small_pack("pencil")


@pytest.fixture()
def small_pack_dir(tmp_path, pencil_small):
    return tamgen.write_pack(pencil_small, tmp_path / "pack")
