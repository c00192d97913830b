"""``tamgen cache``: what the on-disk cache holds (``info``, ``list``) and ``clear``."""

from __future__ import annotations

import os
import time

import click

from .. import cache
from .options import quiet_option

_KINDS = {"surface": "surface maps", "threshold": "threshold maps", "kernels": "compiled kernels"}


@click.group("cache", invoke_without_command=True)
@click.pass_context
def cache_cmd(ctx: click.Context) -> None:
    """The on-disk cache ($XDG_CACHE_HOME/tamgen): surface maps, threshold maps, compiled
    kernels.  Without a sub-command: what it holds and its size (as ``info``).

    Its entries are limited to $TAMGEN_CACHE_LIMIT bytes (e.g. 500MB, 4G; 0 for no
    limit; default 2G): storing one evicts the least recently used beyond it."""
    if ctx.invoked_subcommand is None:
        ctx.invoke(info_cmd, quiet=False)


def _limit_text(limit: int | None) -> str:
    return "no limit" if limit is None else f"limit {cache.human_size(limit)}"


@cache_cmd.command("info")
@quiet_option("Only the size in bytes (for scripts).")
def info_cmd(quiet: bool) -> None:
    """Print where the cache is, what it holds by kind, its size and its limit."""
    report = cache.info()
    text = os.environ.get(cache.LIMIT_VARIABLE, "").strip()
    if text:
        try:
            cache.parse_size(text)
        except ValueError as exc:
            click.echo(f"warning: ${cache.LIMIT_VARIABLE}: {exc}; the default "
                       f"{cache.human_size(cache.DEFAULT_LIMIT)} applies", err=True)
    if quiet:
        click.echo(str(report["bytes"]))
        return
    click.echo(f"{report['path']}: {report['entries']} entries, "
               f"{cache.human_size(report['bytes'])} ({_limit_text(report['limit'])}, "
               f"${cache.LIMIT_VARIABLE})")
    for kind, row in sorted(report["kinds"].items()):
        click.echo(f"  {_KINDS.get(kind, kind)}: {row['entries']} "
                   f"{'file' if row['entries'] == 1 else 'files'}, "
                   f"{cache.human_size(row['bytes'])}")


@cache_cmd.command("list")
@quiet_option("Only the entries' file names, one a line (for scripts).")
def list_cmd(quiet: bool) -> None:
    """Print every entry, most recently used first: kind, size, last use, file."""
    rows = cache.listing()
    now = time.time()
    for row in rows:
        if quiet:
            click.echo(row["key"] + cache.SUFFIX)
            continue
        ago = max(0.0, now - row["used"])
        when = (f"{ago / 86400:.0f} d" if ago >= 86400 else f"{ago / 3600:.0f} h"
                if ago >= 3600 else f"{ago / 60:.0f} min")
        click.echo(f"{row['kind']:10s} {cache.human_size(row['bytes']):>10s}  "
                   f"used {when} ago  {row['key']}{cache.SUFFIX}")
    if not quiet and not rows:
        click.echo(f"{cache.cache_dir()}: no entries")


@cache_cmd.command("clear")
@quiet_option("Print nothing.")
def clear_cmd(quiet: bool) -> None:
    """Delete every cache entry tamgen wrote (they are recomputed when needed)."""
    count, size = cache.clear()
    if not quiet:
        click.echo(f"removed {count} cache entries ({cache.human_size(size)}) from "
                   f"{cache.cache_dir()}", err=True)


__all__ = ["cache_cmd"]
