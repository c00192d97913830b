"""``Material``: how a mesh's surface is shaded, and what a material is given to draw a frame.

A material owns its settings (checked where they are assigned), its GL
programs' defines, its uniforms and its textures; the scene owns the mesh,
the camera, the light and the lines, and sets the uniforms every material
shares (``u_mv``, ``u_proj``, ``u_normal_matrix``, ``u_light``, ``u_ambient``).
A new look is a new subclass in a file of its own, registered in
:data:`tamgen.render.materials.MATERIALS` under its :attr:`Material.name`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from ..colors import RGB
from ..gl.programs import build_program

if TYPE_CHECKING:
    import moderngl

    from ..gl.program_set import ProgramSet
    from ..mesh.data import MeshData


@dataclass
class Frame:
    """What a material is given to draw one frame of the scene's mesh.

    Attributes
    ----------
    ctx : moderngl.Context
    width, height : int
        Frame size in pixels.
    zoom : float
        The camera's zoom (screen-space hatching shrinks with the model).
    mesh : MeshData
        The scene's mesh (its UVs, colours, base-colour texture and topology).
    shaded : MeshData
        The mesh as drawn: split by the smoothing angle.
    smooth_angle : float or None
        The smoothing angle ``shaded`` was split with.
    paper, ink : (r, g, b)
        The drawing's paper and ink colours, 0..255.
    base_texture : moderngl.Texture or None
        The mesh's base-colour texture on the GPU.
    programs : dict
        The scene's program cache: keys are tuples naming the program and its
        defines; everything in it is released with the scene.
    vao : callable
        The scene mesh's vertex array for a program.
    notes : list of str
        Things the user should know (a fallback taken), collected by the scene.
    interactive : bool
        The frame is one of many a person waits on (:attr:`tamgen.render.Scene.interactive`).
    """

    ctx: moderngl.Context
    width: int
    height: int
    zoom: float
    mesh: MeshData
    shaded: MeshData
    smooth_angle: float | None
    paper: RGB
    ink: RGB
    base_texture: moderngl.Texture | None
    programs: dict[tuple, Any]
    vao: Callable[[moderngl.Program], moderngl.VertexArray]
    notes: list[str] = field(default_factory=list)
    interactive: bool = False

    @property
    def two_sided(self) -> bool:
        """Whether the mesh's back faces can show (it is not a closed, outward-wound shell)."""
        topo = self.mesh.topology
        return topo is None or not topo.closed

    def program(self, key: tuple, name: str, defines: dict[str, Any]) -> moderngl.Program:
        """``shaders/<name>`` with ``defines``, compiled once per scene under ``key``."""
        if key not in self.programs:
            self.programs[key] = build_program(self.ctx, name, defines)
        return self.programs[key]


def unit_rgb(rgb: RGB) -> tuple[float, float, float]:
    """An 8-bit colour as the 0..1 floats a uniform takes."""
    return rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0


class Material:
    """The base of every material: a name, checked settings, a program and its uniforms."""

    #: The material's name, the scene's ``mode`` that selects it.
    name: ClassVar[str] = ""

    def prepare(self, frame: Frame) -> None:
        """Get ready to draw ``frame`` (upload what the material needs); called first."""

    def program(self, frame: Frame) -> moderngl.Program | ProgramSet:
        """The program (or set of programs) that draws the mesh in this material."""
        raise NotImplementedError

    def apply(self, program: moderngl.Program | ProgramSet, frame: Frame) -> None:
        """Set the material's own uniforms and bind its textures."""

    def draw(self, program: moderngl.Program | ProgramSet, frame: Frame) -> None:
        """Draw the mesh (by default: the scene's vertex array, once)."""
        import moderngl

        frame.vao(program).render(moderngl.TRIANGLES)

    def mesh_changed(self) -> None:
        """The scene's mesh (or its smoothing) changed: drop what was made for the old one."""

    def release(self) -> None:
        """Free the material's GPU objects; it makes them again if drawn later."""
