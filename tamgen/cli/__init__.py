"""The ``tamgen`` command line: the top of the house.

One module per group of commands (:mod:`.packs`: generate, inspect, bake;
:mod:`.render`: render, view, models; :mod:`.export`, :mod:`.batch`,
:mod:`.cache`, :mod:`.demo`), each imported only when its command runs, so
that ``tamgen generate`` never loads OpenGL.  The command line may import
anything below it (the core, the previewer, its writers and its application);
nothing imports the command line.
"""

from __future__ import annotations

import contextlib
import importlib
import re
import sys
from typing import Any

import click

from .. import __version__
from ..errors import TamgenError

# name -> ("module:attribute", the command's short help); each module owns its command.
# The help lines are copied here so that `tamgen --help` imports no command module
# (numpy, OpenGL, ...): tests/test_cli_consistency.py checks them against the commands.
COMMANDS = {
    "generate": ("tamgen.cli.packs:generate_cmd",
                 "Generate a tonal art map pack into OUTPUT, after Praun, Hoppe, Webb, "
                 "Finkelstein 2001."),
    "inspect": ("tamgen.cli.packs:inspect_cmd",
                "Quality report of PACK (a folder or a bundled pack name)."),
    "bake": ("tamgen.cli.packs:bake_cmd", "Re-render PACK from its strokes.json into OUTPUT."),
    "render": ("tamgen.cli.render:render_cmd",
               "Render MESH (a mesh file: OBJ, PLY, STL, OFF, GLB, glTF) or a bundled MODEL "
               "(see `tamgen models`; default goblet) to a PNG, an SVG drawing (-o x.svg: "
               "hatching and lines as vector paths, one Inkscape layer per tone and line "
               "set), or a turntable (GIF or PNG sequence)."),
    "view": ("tamgen.cli.render:view_cmd",
             "Open a window showing MESH or a bundled MODEL (default goblet) with a pack; the "
             "pack is reloaded when it changes on disk."),
    "models": ("tamgen.cli.render:models_cmd",
               "List the bundled models (use a name wherever a mesh is asked for)."),
    "export": ("tamgen.cli.export:export_cmd",
               "Export PACK (a pack folder, or the bundled `pencil` / `ink`) with its own mip "
               "levels."),
    "demo": ("tamgen.cli.demo:demo_cmd",
             "Render the demo gallery: every bundled model in sketch and cartoon shading."),
    "cache": ("tamgen.cli.cache:cache_cmd",
              ("The on-disk cache ($XDG_CACHE_HOME/tamgen): surface maps, threshold maps, "
               "compiled kernels.")),
    "batch": ("tamgen.cli.batch:batch_cmd",
              "Generate every pack listed in SPEC (TOML or JSON) into OUTPUT."),
    "author": ("tamgen.cli.author:author_cmd",
               "Open a page that regenerates the pack as you change its parameters, on your "
               "model."),
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        module_name, attr = COMMANDS[cmd_name][0].split(":")
        return getattr(importlib.import_module(module_name), attr)

    def resolve_command(self, ctx: click.Context, args: list[str]) -> Any:
        name = args[0] if args else ""
        if name not in COMMANDS and not name.startswith("-"):
            import difflib

            close = difflib.get_close_matches(name, list(COMMANDS), n=1, cutoff=0.6)
            hint = f"did you mean `tamgen {close[0]}`?" if close else "see `tamgen --help`"
            raise click.UsageError(f"no such command {name!r}; {hint}")
        return super().resolve_command(ctx, args)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # Click cuts each description to the terminal width with "..."; show the
        # whole first sentence and let the formatter wrap it instead.
        rows = [(name, COMMANDS[name][1]) for name in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, invoke_without_command=True,
             context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tamgen")
@click.pass_context
def cli(ctx: click.Context) -> None:
    """Tonal art maps for real-time hatching: generate, inspect, bake, render, view, export.

    Every command takes -q/--quiet; what a command wrote is reported on stderr,
    so stdout carries only data (inspect's report, the model list).
    """
    if ctx.invoked_subcommand is None:
        # Bare `tamgen` is a request for help, not a mistake.
        click.echo(ctx.get_help())


def _one_line(text: str) -> str:
    """Messages (click's choice lists among them) folded onto one line."""
    return re.sub(r"\s*\n\s*", " ", str(text)).strip()


def main(argv: list[str] | None = None) -> None:
    """Run the command line; a user's mistake ends in one line, never a traceback.

    Exit codes: 0 done, 1 a failure, 2 a usage mistake, 130 interrupted (Ctrl-C),
    143 terminated (SIGTERM), 129 hung up (SIGHUP); the last three clean up as
    Ctrl-C does.
    """
    from ..signals import interrupts_from_signals

    try:
        with interrupts_from_signals():
            rv = cli.main(args=argv, prog_name="tamgen", standalone_mode=False)
    except click.exceptions.Abort as exc:
        # Click turns Ctrl-C (and end of input at a prompt) into Abort.
        _interrupted(exc)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.UsageError as exc:
        hint = ""
        if exc.ctx is not None and "`tamgen" not in exc.format_message():
            hint = f" (see `{exc.ctx.command_path} --help`)"
        click.echo(f"tamgen: error: {_one_line(exc.format_message())}{hint}", err=True)
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        click.echo(f"tamgen: error: {_one_line(exc.format_message())}", err=True)
        sys.exit(exc.exit_code)
    except TamgenError as exc:
        click.echo(f"tamgen: error: {_one_line(exc)}", err=True)
        sys.exit(getattr(exc, "exit_code", 1))
    except KeyboardInterrupt as exc:
        _interrupted(exc)
    except BrokenPipeError:
        sys.exit(1)
    except SystemError as exc:
        # A Ctrl-C that landed inside a compiled kernel comes out wrapped by numba.
        from ..signals import interrupt_of

        if interrupt_of(exc) is None:
            raise
        _interrupted(exc)
    sys.exit(rv if isinstance(rv, int) else 0)


def _interrupted(exc: BaseException) -> None:
    """End with one line and 128 + the signal's number (130 for Ctrl-C)."""
    from ..signals import describe, exit_code, interrupt_of

    interrupt = interrupt_of(exc) or KeyboardInterrupt()
    with contextlib.suppress(OSError):  # after SIGHUP the terminal may be gone
        click.echo(f"tamgen: {describe(interrupt)}", err=True)
    sys.exit(exit_code(interrupt))
