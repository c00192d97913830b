"""Several compiled variants of one program that take the same uniforms.

The sketch shader on surface coordinates is compiled once per number of patch
layers a face needs (``SURFACE_LAYERS`` 1..3, see render/surface/mapping.py): a
software rasteriser such as llvmpipe runs both sides of every branch, even
on a uniform, so a variant with one texture fetch is the only way to make
the faces inside one patch cost one fetch.  The scene sets its uniforms on a
:class:`ProgramSet` as on one program, and each variant keeps what it uses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import moderngl


class _Member:
    """One uniform of every variant that kept it."""

    def __init__(self, members: list[Any]) -> None:
        self._members = members

    @property
    def array_length(self) -> int:
        return max(m.array_length for m in self._members)

    @property
    def value(self) -> Any:
        return self._members[0].value

    @value.setter
    def value(self, value: Any) -> None:
        for member in self._members:
            n = member.array_length
            if isinstance(value, (list, tuple)) and member.dimension == 1 and len(value) > n:
                # An array the driver shrank to the elements this variant reads.
                member.value = value[0] if n == 1 else tuple(value[:n])
            else:
                member.value = value

    def write(self, data: bytes) -> None:
        for member in self._members:
            member.write(data)


class ProgramSet:
    """Programs set up together: ``name in s``, ``s[name].value = v``, ``s[name].write(b)``.

    Parameters
    ----------
    programs : sequence of moderngl.Program
        The variants, in the order :attr:`programs` gives them back.
    """

    def __init__(self, programs: Sequence[moderngl.Program]) -> None:
        self.programs = list(programs)
        members: dict[str, list[Any]] = {}
        for prog in self.programs:
            for name in prog:
                members.setdefault(name, []).append(prog[name])
        self._members = {name: _Member(m) for name, m in members.items()}

    def __contains__(self, name: str) -> bool:
        return name in self._members

    def __getitem__(self, name: str) -> _Member:
        return self._members[name]

    def release(self) -> None:
        for prog in self.programs:
            prog.release()


__all__ = ["ProgramSet"]
