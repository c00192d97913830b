"""tamgen: tonal art maps (Praun et al. 2001) for real-time hatching.

The public API::

    import tamgen
    pack = tamgen.generate(preset="pencil", seed=1)
    tamgen.write_pack(pack, "mypack")
    pack = tamgen.load_pack("mypack")
    report = tamgen.inspect_pack(pack)
"""

from __future__ import annotations

__version__ = "0.1.0"

from typing import TYPE_CHECKING

from .errors import OutputExistsError, PackError, TamgenError

if TYPE_CHECKING:
    from .pack import Pack, load_pack, write_pack

__all__ = [
    "OutputExistsError",
    "Pack",
    "PackError",
    "TamgenError",
    "__version__",
    "bake",
    "bundled_pack_path",
    "generate",
    "inspect_pack",
    "load_pack",
    "write_pack",
]


def __getattr__(name: str):
    # Each part loads on first use: `tamgen --help` imports no numpy, the generator
    # and the quality report pull in scipy/skimage.
    if name in ("Pack", "load_pack", "write_pack"):
        from . import pack
        return getattr(pack, name)
    if name == "generate":
        from .generator import generate
        return generate
    if name == "bake":
        from .baking import bake
        return bake
    if name == "inspect_pack":
        from .quality import inspect_pack
        return inspect_pack
    if name == "bundled_pack_path":
        from .bundled import bundled_pack_path
        return bundled_pack_path
    raise AttributeError(f"module 'tamgen' has no attribute {name!r}")
