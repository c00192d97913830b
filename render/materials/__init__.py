"""Materials: how a mesh's surface is shaded, one file per look.

* :mod:`.sketch`: :class:`SketchMaterial`, hatching with a tonal art map
  (screen, mesh or surface UVs; threshold or blend tone);
* :mod:`.toon`: :class:`ToonMaterial`, cartoon bands from a colour ramp;
* :mod:`.lambert`: :class:`LambertMaterial`, plain diffuse shading (the baseline);
* :mod:`.holdout`: :class:`HoldoutMaterial`, depth only (the lines pass of ``--passes``);
* :mod:`.base`: :class:`Material` and the :class:`Frame` a material draws;
* :mod:`.textures`: packs, threshold maps, ramps and base colours on the GPU.

A new look is a new :class:`Material` subclass in a file of its own, added to
:data:`MATERIALS`; the scene then draws it, takes ``scene.mode = <its name>``
and forwards its settings as shorthands (``scene.tone``), with no edit of its own.
Materials import the GL plumbing, the surface coordinates and the core's
tone mapping, never the scene.
"""

from __future__ import annotations

from .base import Frame, Material
from .holdout import HoldoutMaterial
from .lambert import LambertMaterial
from .sketch import SketchMaterial
from .toon import ToonMaterial

#: Every material the scene knows, by the name ``scene.mode`` takes.
MATERIALS: dict[str, type[Material]] = {
    cls.name: cls for cls in (SketchMaterial, ToonMaterial, LambertMaterial, HoldoutMaterial)
}

__all__ = ["MATERIALS", "Frame", "HoldoutMaterial", "LambertMaterial", "Material",
           "SketchMaterial", "ToonMaterial"]
