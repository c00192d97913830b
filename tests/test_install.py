"""A plain (non-editable) `pip install .` gives a tamgen that finds its data."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from source_copy import source_copy


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    target = tmp_path_factory.mktemp("site")
    # The dependencies are already in this interpreter; install only tamgen itself,
    # as a built wheel, so nothing can be found through the source tree.
    build = tmp_path_factory.mktemp("build")
    source = source_copy(tmp_path_factory.mktemp("source"))
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
           "--no-build-isolation", "--target", str(target), str(source)]
    env = dict(os.environ, PIP_NO_INPUT="1", TMPDIR=str(build))
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=build)
    assert result.returncode == 0, result.stderr[-2000:]
    INSTALL_OUTPUT["stderr"] = result.stderr
    return target


INSTALL_OUTPUT: dict[str, str] = {}


def test_install_prints_no_deprecation_warnings(installed):
    # license = {text = ...} once made setuptools print ~60 lines of these (issue 12, item 6).
    assert "deprecat" not in INSTALL_OUTPUT["stderr"].lower(), INSTALL_OUTPUT["stderr"][-2000:]


def run_installed(target: Path, cwd: Path, *code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(target))
    return subprocess.run([sys.executable, "-c", "\n".join(code)], capture_output=True,
                          text=True, env=env, cwd=cwd)


def test_installed_package_finds_presets_packs_and_shaders(installed, tmp_path):
    result = run_installed(
        installed, tmp_path,
        "import tamgen, tamgen.shaders, tamgen.render, tamgen.tams",
        "import importlib.util",
        "for name in ('render', 'shaders', 'tams'):",
        "    assert importlib.util.find_spec(name) is None, name",
        "from importlib import resources",
        f"assert tamgen.__file__.startswith({str(installed)!r}), tamgen.__file__",
        "pack = tamgen.load_pack(tamgen.bundled_pack_path('pencil'))",
        "assert pack.n_tones == 6 and pack.sizes[0] == 256",
        "assert tamgen.load_pack(tamgen.bundled_pack_path('ink')).n_levels == 6",
        "from tamgen.params import make_params",
        "for name in ('pencil', 'ink', 'crosshatch'): make_params(name)",
        "glsl = [p.name for p in resources.files('tamgen.shaders').iterdir()]",
        "assert any(n.endswith(('.frag', '.glsl')) for n in glsl), glsl",
        "print('ok')",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ok" in result.stdout


def test_installed_command_line_generates_and_inspects(installed, tmp_path):
    result = run_installed(
        installed, tmp_path,
        "import sys",
        "from tamgen.cli import main",
        "sys.argv = ['tamgen', 'inspect', 'ink']",
        "main()",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "OK" in result.stdout
