"""The ``manifest.json`` every export carries, and the shared writing helpers.

The manifest tells an engine integrator everything needed to bind the files
without reading tamgen's code: which tone lives where (channel, slice or
file), the size of every level, and that the values are linear coverage.
"""

from __future__ import annotations

import io
import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from ..errors import TamgenError
from ..pack import Pack

EXPORT_FORMAT_NAME = "tamgen-export"
EXPORT_FORMAT_VERSION = 1
MANIFEST_NAME = "manifest.json"
GLSL_NAME = "tam_sampling.glsl"
HLSL_NAME = "tam_sampling.hlsl"

COLOUR_SPACE = "linear"
COLOUR_SPACE_NOTE = ("values are linear coverage, not sRGB colour: 255 (1.0) = paper, "
                     "0 = full ink; import as linear / non-colour data so that nothing "
                     "gamma-decodes them (Unity: untick sRGB (Color Texture), or create the "
                     "texture with linear = true; Godot: sample without the source_color hint; "
                     "three.js: texture.colorSpace = NoColorSpace)")
MIP_NOTE = ("the levels are the generator's own drawings (constant stroke width in pixels); "
            "keep them as the texture's mip levels and never let the engine regenerate mips. "
            "The chain stops at the pack's coarsest level, not at 1 px: in OpenGL/WebGL set "
            "GL_TEXTURE_MAX_LEVEL = levels - 1 (or allocate exactly `levels` levels with "
            "glTexStorage2D) or the texture is incomplete; Direct3D, Unity (Texture2D / "
            "Texture2DArray with mipCount = levels) and three.js on WebGL2 (texture.mipmaps) "
            "accept a short chain as it is; Godot's Image needs the chain down to 1x1, so "
            "use the dds export (padded) or append levels down to 1 px")


def glsl_snippet(name: str = GLSL_NAME) -> bytes:
    """A GLSL snippet shipped in ``shaders/``, its includes expanded (self-contained)."""
    from tamgen.shaders import preprocess

    try:
        source = (resources.files("tamgen.shaders") / name).read_text(encoding="utf-8")
        return preprocess(source).encode("utf-8")
    except (OSError, ModuleNotFoundError) as exc:
        raise TamgenError(f"the GLSL snippet shaders/{name} is missing ({exc}); "
                          "reinstall tamgen") from None


def hlsl_snippet(n_tones: int) -> bytes:
    """``shaders/tam_sampling.hlsl`` with its default tone count set to ``n_tones``."""
    try:
        source = (resources.files("tamgen.shaders") / HLSL_NAME).read_text(encoding="utf-8")
    except (OSError, ModuleNotFoundError) as exc:
        raise TamgenError(f"the HLSL snippet shaders/{HLSL_NAME} is missing ({exc}); "
                          "reinstall tamgen") from None
    default = "#ifndef TAM_TONES\n#define TAM_TONES 6\n#endif"
    return source.replace(default, default.replace("6", str(int(n_tones)))).encode("utf-8")


def tone_map_fields(pack: Pack) -> dict[str, Any]:
    """The uniforms of the snippets' tone map (measured tones at the finest level)."""
    from ..tone_map import ToneMap

    tones = ToneMap.from_pack(pack)
    return {
        "u_tam_tones": [round(v, 6) for v in tones.tones],
        "u_tam_contrast": 1.0,
        "note": ("set these uniforms of the GLSL snippet: tamTone(intensity) draws darkness "
                 "(1 - intensity^u_tam_contrast) * u_tam_tones[last], between the two measured "
                 "tones that bracket it; blank paper is tone -1, so full light is paper white"),
    }


def base_manifest(pack: Pack, export_format: str) -> dict[str, Any]:
    """The fields every export's manifest shares.

    Parameters
    ----------
    pack : Pack
        The exported pack.
    export_format : str
        The export format name (``packed-rgb``, ``array``, ``dds``, ``zip``).

    Returns
    -------
    dict
        JSON-ready fields; the format adds its own layout (channels, slices, files).
    """
    source = pack.manifest
    manifest: dict[str, Any] = {
        "format": EXPORT_FORMAT_NAME,
        "format_version": EXPORT_FORMAT_VERSION,
        "export": export_format,
        "name": pack.name,
        "tones": pack.n_tones,
        "tone_order": "0 = lightest ... tones-1 = darkest",
        "levels": pack.n_levels,
        "sizes": pack.sizes,
        "level_order": "0 = finest (GL mip level 0) ... levels-1 = coarsest",
        "colour_space": COLOUR_SPACE,
        "colour_space_note": COLOUR_SPACE_NOTE,
        "mip_chain": {"levels": pack.n_levels, "complete_to_1px": pack.sizes[-1] == 1,
                      "note": MIP_NOTE},
        "glsl": GLSL_NAME,
        "glsl_reference": GLSL_NAME,
        "hlsl": HLSL_NAME,
        "measured": [[round(v, 6) for v in row] for row in pack.measured()],
        "tone_map": tone_map_fields(pack),
    }
    # Provenance, when the pack has it: enough to regenerate the same pack.
    for key in ("generator", "preset", "seed", "targets", "params"):
        if key in source:
            manifest[key] = source[key]
    return manifest


def write_manifest(manifest: dict[str, Any], folder: Path,
                   snippet: tuple[str, str] | None = None) -> None:
    """Write ``manifest.json``, the reference GLSL and the format's own snippet into ``folder``.

    Parameters
    ----------
    manifest : dict
        The manifest; its ``glsl`` field is set to the snippet that samples this layout.
    folder : Path
        The export folder being written.
    snippet : (str, str), optional
        ``(file name, GLSL source)`` sampling this export's layout, when it differs
        from the layout the reference snippet samples.
    """
    if snippet is not None:
        name, source = snippet
        manifest["glsl"] = name
        manifest["glsl_reference_note"] = (
            f"{GLSL_NAME} is the previewer's reference sampler; it samples Praun's layout "
            f"(three tones per RGB texture, as packed-rgb writes it). {name} samples this "
            "export's own layout")
        (folder / name).write_text(source, encoding="utf-8", newline="\n")
    # "\n" on every platform, so that the bytes do not depend on the OS either.
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, ensure_ascii=False) + "\n",
                                        encoding="utf-8", newline="\n")
    (folder / GLSL_NAME).write_bytes(glsl_snippet())
    # The same sampling functions in HLSL (Unity, Unreal, Direct3D), beside the GLSL.
    (folder / HLSL_NAME).write_bytes(hlsl_snippet(int(manifest.get("tones", 6))))


def read_manifest(path: str | os.PathLike, expect: str | None = None) -> dict[str, Any]:
    """Read an export's ``manifest.json`` (``path`` is the export folder or the file).

    Parameters
    ----------
    path : path-like
        The export folder or its manifest.
    expect : str, optional
        The export format the folder must hold (``packed-rgb``, ``array``, ``dds``).

    Raises
    ------
    TamgenError
        When the file is missing, is not a tamgen export manifest, or holds
        another format than ``expect``.
    """
    path = Path(path)
    if path.is_dir():
        path = path / MANIFEST_NAME
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TamgenError(f"{path} is not a readable export manifest ({exc}); "
                          "re-run `tamgen export`") from None
    if not isinstance(manifest, dict) or manifest.get("format") != EXPORT_FORMAT_NAME:
        raise TamgenError(f"{path} is not a {EXPORT_FORMAT_NAME} manifest; re-run `tamgen export`")
    if expect is not None and manifest.get("export") != expect:
        raise TamgenError(f"{path.parent} is a {manifest.get('export')} export, not {expect}")
    return manifest


def write_png(array: np.ndarray, path: Path) -> None:
    """Write a ``uint8`` (H, W) grey or (H, W, 3) RGB array as PNG, same bytes every time."""
    path.write_bytes(png_bytes(array))


def png_bytes(array: np.ndarray) -> bytes:
    """The PNG file of a ``uint8`` (H, W) grey or (H, W, 3) RGB array, same bytes every time."""
    mode = "L" if array.ndim == 2 else "RGB"
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array, dtype=np.uint8), mode=mode).save(
        buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def read_png(path: Path, mode: str) -> np.ndarray:
    """Read a PNG as a ``uint8`` array in Pillow ``mode`` (``"L"`` or ``"RGB"``)."""
    try:
        with Image.open(path) as im:
            if im.mode != mode:
                raise TamgenError(f"{path} is {im.mode}, expected {mode}; re-run `tamgen export`")
            return np.asarray(im, dtype=np.uint8).copy()
    except (OSError, SyntaxError, ValueError) as exc:
        raise TamgenError(f"{path} is not a readable PNG ({exc}); re-run `tamgen export`") from None
