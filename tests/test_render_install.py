"""A plain (non-editable) install renders: the shaders ship as package data."""

from __future__ import annotations

import os
import subprocess
import sys

from source_copy import source_copy


def test_installed_package_renders_every_mode(tmp_path):
    target, build = tmp_path / "site", tmp_path / "build"
    build.mkdir()
    source = source_copy(tmp_path / "source")
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
           "--no-build-isolation", "--target", str(target), str(source)]
    env = dict(os.environ, PIP_NO_INPUT="1", TMPDIR=str(build))
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=build)
    assert result.returncode == 0, result.stderr[-2000:]
    code = "\n".join([
        "import tamgen.render, numpy as np",
        f"assert tamgen.render.__file__.startswith({str(target)!r}), tamgen.render.__file__",
        "from tamgen.render import Scene",
        "s = Scene(width=64, height=48)",
        "s.set_mesh('goblet')",
        "for mode, pp in (('sketch', False), ('sketch', True), ('toon', False),",
        "                 ('lambert', False)):",
        "    s.mode, s.per_pixel = mode, pp",
        "    img = s.render()",
        "    assert img.std() > 5, mode",
        "print('ok')",
    ])
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(target)), cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "ok" in run.stdout
