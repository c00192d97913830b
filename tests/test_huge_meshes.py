"""Huge meshes are refused before the work, in one line (issue 25, 2).

Surface coordinates for 5.24M faces took 12.3 GB, and a smaller machine's OOM
killer ended the run without a word; a 6.47M-face web export wrote 657 MB of
script that Chromium never loads.  Both are now estimated first: surface
coordinates against the memory available (``TAMGEN_MEMORY_LIMIT`` lifts it), the
page's script against the longest string a browser holds.
"""

from __future__ import annotations

import numpy as np
import pytest
from cli_run import one_line, run
from tamgen.render.surface import mapping
from tamgen.render.web import export as web

from tamgen import memory


def _torus_file(path, n=160, m=160):
    """A bumpy torus of 2 n m triangles, as a binary PLY."""
    import trimesh

    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n, endpoint=False),
                       np.linspace(0, 2 * np.pi, m, endpoint=False), indexing="ij")
    r = 0.35 * (1 + 0.1 * np.sin(7 * u) * np.cos(5 * v))
    points = np.stack([(1 + r * np.cos(v)) * np.cos(u), (1 + r * np.cos(v)) * np.sin(u),
                       r * np.sin(v)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a, b = i * m + j, (i + 1) % n * m + j
    c, d = (i + 1) % n * m + (j + 1) % m, i * m + (j + 1) % m
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    trimesh.Trimesh(points, faces, process=False).export(path)
    return path


@pytest.fixture(scope="module")
def torus(tmp_path_factory):
    return _torus_file(tmp_path_factory.mktemp("mesh") / "torus.ply")  # 51,200 faces


def test_surface_coordinates_past_the_available_memory_are_refused_first(
        torus, tmp_path, capsys, monkeypatch):
    # As on a machine with 100 MB free: 51,200 faces need about 130 MB.
    monkeypatch.delenv(memory.ENV, raising=False)
    monkeypatch.setattr(memory, "available_memory", lambda: 100 << 20)
    computed = []
    monkeypatch.setattr(mapping, "lapped_coordinates",
                        lambda *a, **k: computed.append(1) or pytest.fail("computed"))
    out = tmp_path / "frame.png"
    code, _, err = run(["render", torus, "--uv", "surface", "-q", "-o", out], capsys)
    line = one_line(err)
    assert code == 1
    assert "51,200 faces would need about 127 MB of memory, more than 100 MB" in line
    assert "the memory available on this machine" in line
    assert "--uv screen" in line and "TAMGEN_MEMORY_LIMIT=1G" in line
    assert not computed and list(tmp_path.iterdir()) == []


def test_the_memory_limit_can_be_set_and_lifted(torus, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(memory.ENV, "64M")
    code, _, err = run(["export", "ink", "-f", "web", "--mesh", torus, "--uv", "surface",
                        "-q", "-o", tmp_path / "web"], capsys)
    assert code == 1 and "more than 64 MB (TAMGEN_MEMORY_LIMIT=64M)" in one_line(err)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setenv(memory.ENV, "lots")
    code, _, err = run(["render", torus, "--uv", "surface", "-q", "-o", tmp_path / "f.png"],
                       capsys)
    assert code == 1 and "TAMGEN_MEMORY_LIMIT='lots' is not a size" in one_line(err)


def test_the_check_counts_the_refined_mesh_and_reads_sizes(torus):
    # The figure is per face of the refined mesh; the check passes the real count.
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.refine import refine

    data = resolve_mesh(torus)
    assert len(refine(data, mapping.MAX_EDGE).faces) == len(data.faces) == 51_200
    assert memory.parse_size("16G") == 16 << 30 and memory.parse_size("1500m") == 1500 << 20
    assert memory.parse_size("123456") == 123456


def test_a_page_no_browser_could_load_is_refused_first(torus, tmp_path, capsys, monkeypatch):
    # The estimate holds: the page's script is about what PAGE_BYTES_PER_FACE says.
    out = tmp_path / "web"
    assert run(["export", "ink", "-f", "web", "--mesh", torus, "-q", "-o", out], capsys)[0] == 0
    size = (out / "tamgen-data.js").stat().st_size
    estimate = 51_200 * web.PAGE_BYTES_PER_FACE
    assert 0.8 * estimate < size < 1.1 * estimate
    # A mesh 100 times larger than a 5 MB browser would load (as 6.47M faces are for
    # a real one): refused before any work, nothing written.
    monkeypatch.setattr(web, "MAX_PAGE_SCRIPT", 50_000)
    code, _, err = run(["export", "ink", "-f", "web", "--mesh", torus, "-q", "-o",
                        tmp_path / "big"], capsys)
    line = one_line(err)
    assert code == 1 and "51,200 faces would make a page script" in line
    assert "more than a browser can load" in line and "fewer than about 476 faces" in line
    assert not (tmp_path / "big").exists()
