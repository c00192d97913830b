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
    assert tool.regenerated(stale) == tool.regenerated(README)
    assert tool.regenerated(README) == README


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
