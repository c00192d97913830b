"""A cold numba compile says so on a terminal; a warm one, a log or --quiet stay silent."""

from __future__ import annotations

import subprocess
import sys
import types

import pytest
from click.testing import CliRunner

from tamgen import jit, messages, progress


def _twice(x):
    return 2.0 * x


@pytest.fixture
def terminal(monkeypatch):
    """stderr as a terminal, and no --quiet left over from another test."""
    monkeypatch.setattr(messages, "on_terminal", lambda: True)
    monkeypatch.setattr(progress, "on_terminal", lambda: True)  # the bars ask it there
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
    code = ("import sys, tamgen, tamgen.cli, tamgen.render, tamgen.cli.render\n"
            "from tamgen.render import Scene\n"
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_the_viewer_loads_its_frame_kernels_before_opening_the_window():
    # So a cold compile is a notice in the terminal, not a frozen first frame.
    code = ("import sys\n"
            "from tamgen.render.app.window import _load_frame_kernels\n"
            "walk = 'tamgen.render.lines.silhouette_kernels'\n"
            "_load_frame_kernels(100)\n"
            "small = walk in sys.modules, 'tamgen.render.lines.chain_kernels' in sys.modules\n"
            "_load_frame_kernels(200_000)\n"
            "print(*small, walk in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "True", "True"]


def test_a_notice_during_a_progress_bar_gets_a_line_of_its_own(capsys, monkeypatch, terminal):
    import click._termui_impl

    from tamgen.progress import progress_bar

    # The bar drawn as on a terminal: redrawn in place, its line open until it ends.
    monkeypatch.setattr(click._termui_impl, "isatty", lambda stream: True)
    with progress_bar(3, "working") as bar:
        messages.notice("first")
        messages.notice("second")
        bar.update(1)
        messages.notice("third")
    err = capsys.readouterr().err
    # Each notice ends the bar's open line first, and only then: no blank lines.
    assert err.count("\ntamgen: first\n") == 1
    assert "tamgen: first\ntamgen: second\n" in err
    assert err.count("\ntamgen: third\n") == 1
    assert "\n\ntamgen:" not in err
    messages.notice("after")
    assert capsys.readouterr().err == "tamgen: after\n"
