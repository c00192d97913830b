"""A cold numba compile says so on a terminal; a warm one, a log or --quiet stay silent."""

from __future__ import annotations

import subprocess
import sys
import types

import pytest
from click.testing import CliRunner

from tamgen import jit, messages


def _twice(x):
    return 2.0 * x


@pytest.fixture
def terminal(monkeypatch):
    """stderr as a terminal, and no --quiet left over from another test."""
    monkeypatch.setattr(messages, "on_terminal", lambda: True)
    monkeypatch.setattr(messages, "_quiet", False)


def _compile(source_file) -> types.ModuleType:
    module = types.ModuleType("tamgen_test_kernels")
    jit.compile_kernels(module, (source_file,), {"twice": (_twice, "float64(float64)")},
                        label="the test kernel")
    return module


def test_a_cold_compile_says_so_once_then_loads_silently(tmp_path, monkeypatch, capsys,
                                                         terminal):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    source = tmp_path / "source.txt"
    source.write_text("version 1")
    module = _compile(source)
    assert module.twice(1.5) == 3.0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "compiling the test kernel" in err
    assert str(tmp_path) in err  # says where the compiled code is kept
    _compile(source)
    assert capsys.readouterr().err == ""
    source.write_text("version 2")  # a changed source is a new key: compiled again
    _compile(source)
    assert "compiling the test kernel" in capsys.readouterr().err


def test_no_notice_off_a_terminal_or_under_quiet(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "a"))
    monkeypatch.setattr(messages, "_quiet", False)
    monkeypatch.setattr(messages, "on_terminal", lambda: False)
    source = tmp_path / "source.txt"
    source.write_text("x")
    _compile(source)
    assert capsys.readouterr().err == ""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    monkeypatch.setattr(messages, "on_terminal", lambda: True)
    messages.set_quiet(True)
    _compile(source)
    assert capsys.readouterr().err == ""


def test_the_quiet_option_reaches_notices(monkeypatch):
    from tamgen.cli import cli

    monkeypatch.setattr(messages, "_quiet", False)
    result = CliRunner().invoke(cli, ["cache", "info", "-q"])
    assert result.exit_code == 0, result.output
    assert messages.is_quiet()
    result = CliRunner().invoke(cli, ["cache", "info"])
    assert result.exit_code == 0, result.output
    assert not messages.is_quiet()


def test_importing_the_previewer_compiles_nothing():
    # numba and the compiled kernels load when a frame needs them (the line pass,
    # a surface preprocess), not when a script imports tamgen.
    code = ("import sys, tamgen, tamgen.cli, tamgen.render, tamgen.render.cli\n"
            "from tamgen.render import Scene\n"
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
