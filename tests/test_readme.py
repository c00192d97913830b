"""The README states facts the tool can check (issue 12, items 5 and 17)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _update_readme():
    path = ROOT / "docs" / "update_readme.py"
    spec = importlib.util.spec_from_file_location("update_readme", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generated_sections_match_the_real_output():
    tool = _update_readme()
    sections = tool.sections(README)
    assert "tamgen models" in sections
    for command, body in sections.items():
        assert body == tool.render_section(command), \
            f"the README's `{command}` section is stale; run `make readme`"


def test_regenerating_refreshes_a_stale_section():
    tool = _update_readme()
    # The README's state before issue 12: a hand-written count.
    stale = re.sub(r"^(cross\s+)\d+", r"\g<1>1728", README, flags=re.M)
    assert stale != README
    fresh = tool.without_seconds
    assert fresh(tool.regenerated(stale)) == fresh(tool.regenerated(README))
    assert fresh(tool.regenerated(README)) == fresh(README)


def test_the_models_section_lists_every_model_with_its_real_size():
    from tamgen.render.mesh.models import list_models, load_model

    body = _update_readme().sections(README)["tamgen models"]
    for name in list_models():
        faces = len(load_model(name).faces)
        assert re.search(rf"^{re.escape(name)}\s+{faces}\s+triangles", body, re.M), name


def test_readme_and_egl_error_name_the_same_system_packages(monkeypatch):
    import tamgen.render.gl.context as context
    from tamgen.render.errors import GLUnavailableError

    assert context.SYSTEM_PACKAGES in README
    monkeypatch.setattr(context, "_offscreen", None)
    monkeypatch.setenv("TAMGEN_GL_BACKEND", "no-such-backend")
    with pytest.raises(GLUnavailableError) as exc:
        context.offscreen_context()
    assert context.SYSTEM_PACKAGES in str(exc.value)


def test_readme_says_how_to_run_tamgen_and_make_demo_prints_it():
    assert ".venv/bin/tamgen" in README and ". .venv/bin/activate" in README
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    recipe = re.search(r"^demo:.*\n((?:\t.*\n)+)", makefile, re.M).group(1).splitlines()
    assert "tamgen demo" in recipe[0]
    assert "echo" in recipe[-1] and "$(BIN)/tamgen" in recipe[-1] and "activate" in recipe[-1]


def test_demo_page_names_the_renderer_it_ran_on(tmp_path):
    from tamgen.cli.demo import _index

    _index(tmp_path, [], [], [], "turntable.gif", "Imaginary GPU 9000")
    page = (tmp_path / "index.html").read_text()
    assert "Imaginary GPU 9000" in page and "llvmpipe" not in page


def test_the_tour_shows_what_the_commands_print_now():
    """Every session (the tour's generate, inspect, render, export and mistakes) is real output."""
    tool = _update_readme()
    bodies = tool.session_bodies(README)
    assert len(bodies) >= 3
    commands = [c for body in bodies for c in tool.session_commands(body)]
    assert "tamgen generate --preset pencil --seed 7 -o mypack" in commands
    assert "tamgen inspect mypack" in commands
    for shown, now in zip(bodies, tool.render_sessions(bodies), strict=True):
        assert tool.without_seconds(shown) == tool.without_seconds(now), \
            "the README's tour is stale; run `make readme`"


def test_a_stale_tour_is_caught():
    """The README before issue 24 showed 846 strokes for the pack the tour makes (838 now)."""
    tool = _update_readme()
    body = tool.session_bodies(README)[0]
    stale = re.sub(r"\d+ strokes", "846 strokes", body)
    assert stale != body
    assert tool.without_seconds(stale) != tool.without_seconds(tool.render_sessions([body])[0])


def test_help_counts_and_lists_what_it_describes(capsys):
    from cli_run import run

    from tamgen.cli.demo import VIEWS
    from tamgen.cli.render import PAPER_NAMES
    from tamgen.vector.document import PAPER_SIZES

    numbers = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")
    _, out, _ = run(["demo", "--help"], capsys)
    assert f"{numbers[len(VIEWS)].capitalize()} views per model" in " ".join(out.split())
    assert tuple(PAPER_SIZES) == PAPER_NAMES
    _, out, _ = run(["render", "--help"], capsys)
    text = " ".join(out.split())
    assert ", ".join(PAPER_SIZES) + " or WxHmm" in text
