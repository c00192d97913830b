"""The rule for a limit a user sets in an environment variable.

``TAMGEN_MEMORY_LIMIT`` (:mod:`tamgen.memory`) and ``TAMGEN_WORK_LIMIT``
(:mod:`tamgen.work`) read alike: unset, the limit's own default; ``off``,
``none`` or ``0``, no check; anything else, an amount in that limit's units.
Each module keeps its units, its parser and its message.
"""

from __future__ import annotations

import os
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


__all__ = ["OFF", "env_limit"]
