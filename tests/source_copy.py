"""A copy of the files a build of tamgen reads, for the tests that install it.

pip builds a source tree in place (its ``build/`` folder).  Two tests installing the
checkout at once (``test_install`` and ``test_render_install`` on two workers) wrote
the same ``build/bdist.*/wheel`` there, and one failed with "File exists"; a failed
build also left that folder behind for every later run.  Each install builds its own
copy instead.  The kernels built in place come along, so the copy's build reuses
them (setup.py's up-to-date check) instead of compiling again.
"""

from __future__ import annotations

import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# pyproject.toml's package-dir, and the files its build reads.
PACKAGE_FOLDERS = ("tamgen", "render", "shaders", "tams")
BUILD_FILES = ("setup.py", "pyproject.toml", "README.md")


def source_copy(dest: Path, built_kernels: bool = True) -> Path:
    """Copy the package's sources to ``dest``; ``dest``.  ``built_kernels=False`` leaves
    out the kernels built in place, for a build that must compile (or fail to)."""
    skip = ["__pycache__", "*.egg-info"] + ([] if built_kernels else ["*.so", "*.pyd"])
    for name in PACKAGE_FOLDERS:
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns(*skip))
    for name in BUILD_FILES:
        shutil.copy(ROOT / name, dest / name)
    return dest
