"""The rule for a limit a user sets in an environment variable.

``TAMGEN_MEMORY_LIMIT`` (:mod:`tamgen.memory`), ``TAMGEN_WORK_LIMIT``
(:mod:`tamgen.work`) and ``TAMGEN_CACHE_LIMIT`` (:mod:`tamgen.cache`) read
alike: unset, the limit's own default; ``off``, ``none`` or ``0``, no limit;
anything else, an amount in that limit's units.  The two sizes (memory, cache)
are read by one rule, :func:`parse_bytes`.  Each module keeps its units and its
message.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable

#: Values that turn a limit off.
OFF = ("off", "none", "0")


def env_limit(env: str, parse: Callable[[str], int],
              default: Callable[[], tuple[int | None, str]]) -> tuple[int | None, str]:
    """The limit ``env`` sets (None: no check) and where it comes from, for the message.

    Parameters
    ----------
    env : str
        The environment variable.
    parse : callable
        Its value to an amount; raises :class:`tamgen.errors.TamgenError` naming the
        variable and the form it takes.
    default : callable
        ``(limit, source)`` when the variable is unset.
    """
    setting = os.environ.get(env, "").strip()
    if setting.lower() in OFF:
        return None, f"{env}=off"
    if setting:
        return parse(setting), f"{env}={setting}"
    return default()


_BINARY = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
# A plain or decimal number, with an exponent (1e9, as Python and the shell's tools
# print sizes) or a unit, not both.
_SIZE = re.compile(r"\s*((?:\d+\.?\d*|\.\d+)(?:e\d+)?)\s*([KMGT]?)(?:I?B)?\s*", re.IGNORECASE)


def parse_bytes(text: str) -> int:
    """Bytes of ``16G``, ``1500M``, ``500MB``, ``2GiB``, ``1.5g``, ``.5G``, ``123456`` or
    ``1e9``: binary units (K = 1024), the ``B`` and ``iB`` optional, case ignored.

    Raises
    ------
    ValueError
        If ``text`` is not such a size (the caller names the setting and the form).
    """
    match = _SIZE.fullmatch(str(text))
    if match is None or ("e" in match.group(1).lower() and match.group(2)):
        raise ValueError(f"{text!r} is not a size")
    value = float(match.group(1)) * _BINARY[match.group(2).upper()]
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a size")
    return int(value)


__all__ = ["OFF", "env_limit", "parse_bytes"]
