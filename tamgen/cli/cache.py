"""``tamgen cache info`` and ``tamgen cache clear``."""

from __future__ import annotations

import click

from .. import cache
from .options import quiet_option


@click.group("cache")
def cache_cmd() -> None:
    """The on-disk cache ($XDG_CACHE_HOME/tamgen): surface fields, compiled kernels."""


@cache_cmd.command("info")
@quiet_option("Only the size in bytes (for scripts).")
def info_cmd(quiet: bool) -> None:
    """Print where the cache is, its number of entries and their size."""
    report = cache.info()
    if quiet:
        click.echo(str(report["bytes"]))
        return
    click.echo(f"{report['path']}: {report['entries']} entries, "
               f"{cache.human_size(report['bytes'])}")


@cache_cmd.command("clear")
@quiet_option("Print nothing.")
def clear_cmd(quiet: bool) -> None:
    """Delete every cache entry tamgen wrote (they are recomputed when needed)."""
    count, size = cache.clear()
    if not quiet:
        click.echo(f"removed {count} cache entries ({cache.human_size(size)}) from "
                   f"{cache.cache_dir()}", err=True)


__all__ = ["cache_cmd"]
