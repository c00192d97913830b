"""Memory a piece of work will take, checked before it starts (issue 25, huge meshes).

Surface coordinates for a 5.24M-face mesh took 12.3 GB: on a smaller machine the
kernel's OOM killer ends such a run without a word, minutes in.  Work whose
memory grows with its input estimates it first (from figures measured on the
work itself, see the callers) and :func:`check_memory` refuses in one line when
the estimate is more than the limit, naming the limit and how to lift it.

The limit is the memory the system says is available now (``MemAvailable`` in
``/proc/meminfo``), or ``TAMGEN_MEMORY_LIMIT`` when set: a size such as
``16G``, ``1500M``, a number of bytes, or ``off`` for no check.  Without
``/proc/meminfo`` (not Linux) and without the variable nothing is refused.
"""

from __future__ import annotations

from .errors import TamgenError
from .limits import env_limit, parse_bytes

ENV = "TAMGEN_MEMORY_LIMIT"


class MemoryLimitError(TamgenError):
    """Work that would need more memory than the limit allows (exit 1)."""


def parse_size(text: str) -> int:
    """Bytes of ``16G``, ``1500M``, ``512k`` or ``123456`` (:func:`tamgen.limits.parse_bytes`)."""
    try:
        return parse_bytes(text)
    except ValueError:
        raise TamgenError(f"{ENV}={text!r} is not a size; give e.g. 16G, 1500M or off") from None


def available_memory() -> int | None:
    """Bytes the system can give a process now (``MemAvailable``), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def memory_limit() -> tuple[int | None, str]:
    """The limit in bytes (None: no check) and where it comes from, for the message."""
    return env_limit(ENV, parse_size,
                     lambda: (available_memory(), "the memory available on this machine"))


def format_size(n: float) -> str:
    """``12.3 GB``, ``640 MB`` (powers of 1024, as the limit is given)."""
    for unit, scale in (("GB", 1 << 30), ("MB", 1 << 20)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}" if unit == "GB" else f"{n / scale:.0f} {unit}"
    return f"{n / 1024:.0f} KB"


def check_memory(what: str, needed: int, smaller: str) -> None:
    """Refuse work estimated to need ``needed`` bytes when that passes the limit.

    Parameters
    ----------
    what : str
        The work, for the message ("surface coordinates for 5,240,000 faces").
    needed : int
        Its estimated peak memory in bytes.
    smaller : str
        How to ask for less ("simplify the mesh, or use --uv screen").

    Raises
    ------
    MemoryLimitError
        One line: the estimate, the limit, how to ask for less and how to lift it.
    """
    limit, source = memory_limit()
    if limit is None or needed <= limit:
        return
    lift = f"to try anyway, set {ENV}={_round_up(needed)} (or off)"
    raise MemoryLimitError(f"{what} would need about {format_size(needed)} of memory, more "
                           f"than {format_size(limit)} ({source}); {smaller}; {lift}")


def _round_up(n: int) -> str:
    return f"{-(-n // (1 << 30))}G"


__all__ = ["ENV", "MemoryLimitError", "available_memory", "check_memory", "format_size",
           "memory_limit", "parse_size"]
