"""Shared fixtures: small generated packs, made once per session with fixed seeds."""

from __future__ import annotations

import os
import shutil
import signal
import tempfile

import pytest

import tamgen

# Small enough to generate in a fraction of a second, large enough to have
# four real levels and cross-hatching.
SMALL = {"size": 64, "min_size": 8, "candidates": 48}


def small_pack(preset: str = "pencil", seed: int = 3, **overrides):
    return tamgen.generate(preset, seed=seed, overrides={**SMALL, **overrides})


def pytest_configure(config):
    """The test run caches into a folder of its own, never the user's ~/.cache/tamgen.

    Set before collection, not in a fixture: a test module that imports a kernel
    module at collection time fixes the kernels' cache folder then (under
    ``TAMGEN_JIT=1``, or with kernels edited since the build, numba compiles into
    it), and a module-level pack or mesh may reach the data cache.  Each xdist
    worker configures its own.
    """
    # A shell without job control starts a background job (`make test &` in a script)
    # with Ctrl-C ignored, and every process the tests start inherits that: the tests
    # that press Ctrl-C on a tamgen command would find it ignored, as tamgen rightly
    # leaves an ignored SIGINT ignored.  The tests press Ctrl-C, so it must reach them.
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    config._tamgen_saved_xdg = os.environ.get("XDG_CACHE_HOME")
    config._tamgen_xdg = tempfile.mkdtemp(prefix="pytest-xdg-cache-")
    os.environ["XDG_CACHE_HOME"] = config._tamgen_xdg


# The test files that keep a worker longest (seconds of one worker in a 2-core run:
# 33, 27, 22, 14, 11, 7, 7, 6, 6), in that order, first.  pytest-xdist hands each
# worker a file at a time as it runs dry (make test: --dist loadfile, whose own
# ordering by test count is turned off); started last, the 33 s file ran on one
# worker while the other had finished.
SLOW_FILES = ("test_corrupt_cache.py", "test_author_browser.py", "test_web_browser.py",
              "test_fuzz.py", "test_gltf_browser.py", "test_render_tone.py",
              "test_web_surface.py", "test_interrupted.py", "test_svg.py")


def pytest_collection_modifyitems(session, config, items):
    """The slow files first (SLOW_FILES), the rest as collected."""
    rank = {name: i for i, name in enumerate(SLOW_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def pytest_unconfigure(config):
    folder = getattr(config, "_tamgen_xdg", None)
    if folder is None:
        return
    saved = config._tamgen_saved_xdg
    if saved is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = saved
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="session", params=["pencil", "ink", "crosshatch"])
def any_small_pack(request):
    return small_pack(request.param)


@pytest.fixture(scope="session")
def pencil_small():
    return small_pack("pencil")


@pytest.fixture()
def small_pack_dir(tmp_path, pencil_small):
    return tamgen.write_pack(pencil_small, tmp_path / "pack")
