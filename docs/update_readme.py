"""Regenerate the README's sections that show real command output (``make readme``).

A generated section sits between two HTML comments, invisible on GitHub::

    <!-- generated: tamgen models -->
    ```
    $ tamgen models
    ...the real output...
    ```
    <!-- end generated -->

A *session* shows a few commands and what each prints (stdout and stderr, as
a terminal shows them), run one after another in one fresh folder, every
session of the README in the same folder and in order (the tour makes a pack
in one and exports it in a later one)::

    <!-- generated session -->
    ```
    $ tamgen generate --preset pencil --seed 7 -o mypack
    wrote mypack: ...
    ```
    <!-- end generated -->

Its command lines are the ``$ `` lines already there; ``make readme`` runs them
and writes their output under them.  Besides ``tamgen ...``, a line may use
``mkdir DIR`` and ``echo TEXT > FILE``, joined with ``&&``.

``tests/test_readme.py`` fails when a section differs from what the command
prints now (seconds aside: they are the machine's), so the README cannot drift
from the tool (e.g. when a model is added).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import sys
import tempfile
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION_RE = re.compile(
    r"(<!-- generated: (?P<cmd>[^>]*?) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)
SESSION_RE = re.compile(r"(<!-- generated session -->\n)(?P<body>.*?)(<!-- end generated -->)",
                        re.S)
SECONDS_RE = re.compile(r"\b\d+(\.\d+)? s\b")


def command_output(command: str) -> str:
    """What ``command`` (``tamgen ...``) prints on stdout, run in this interpreter."""
    from click.testing import CliRunner

    from tamgen.cli import cli

    argv = shlex.split(command)
    if argv[0] != "tamgen":
        raise ValueError(f"a generated README section runs tamgen, not {argv[0]!r}")
    result = CliRunner().invoke(cli, argv[1:], catch_exceptions=False)
    if result.exit_code != 0:
        raise RuntimeError(f"`{command}` failed with exit {result.exit_code}")
    return result.stdout


def render_section(command: str) -> str:
    """The fenced block a section holds: the command line and its output."""
    return f"```\n$ {command}\n{command_output(command).rstrip()}\n```\n"


def session_commands(body: str) -> list[str]:
    """The command lines a session's body shows (its ``$ `` lines, as written)."""
    return [line[2:] for line in body.splitlines() if line.startswith("$ ")]


def _run_line(line: str, out: io.StringIO) -> None:
    """Run one session line in the current folder, its output into ``out``."""
    from tamgen.cli import main

    tokens = shlex.split(line, comments=True)
    parts: list[list[str]] = [[]]
    for token in tokens:
        if token == "&&":
            parts.append([])
        else:
            parts[-1].append(token)
    for argv in parts:
        if argv[0] == "mkdir" and len(argv) == 2:
            Path(argv[1]).mkdir()
        elif argv[0] == "echo" and len(argv) == 4 and argv[2] == ">":
            Path(argv[3]).write_text(argv[1] + "\n", encoding="utf-8")
        elif argv[0] == "tamgen":
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                try:
                    main(argv[1:])
                except SystemExit:
                    pass
        else:
            raise ValueError(f"a README session runs tamgen, mkdir and echo, not {argv[0]!r}")


def render_sessions(bodies: list[str]) -> list[str]:
    """Each session's fenced block, its commands run in order in one fresh folder."""
    blocks = []
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="tamgen-readme-") as tmp:
        saved = os.environ.get("XDG_CACHE_HOME")
        os.environ["XDG_CACHE_HOME"] = str(Path(tmp) / ".cache")
        os.chdir(tmp)
        try:
            for body in bodies:
                lines = ["```"]
                for i, command in enumerate(session_commands(body)):
                    out = io.StringIO()
                    _run_line(command, out)
                    if i and not lines[-1].startswith("$ ") and out.getvalue().strip():
                        lines.append("")
                    lines.append(f"$ {command}")
                    lines += out.getvalue().rstrip().splitlines()
                blocks.append("\n".join(lines) + "\n```\n")
        finally:
            os.chdir(here)
            if saved is None:
                os.environ.pop("XDG_CACHE_HOME", None)
            else:
                os.environ["XDG_CACHE_HOME"] = saved
    return blocks


def session_bodies(text: str) -> list[str]:
    """The bodies the README's sessions hold now, in order."""
    return [m.group("body") for m in SESSION_RE.finditer(text)]


def without_seconds(text: str) -> str:
    """``text`` with durations (``2.2 s``) masked: they are the machine's, not the tool's."""
    return SECONDS_RE.sub("N s", text)


def regenerated(text: str) -> str:
    """``text`` with every generated section and session refreshed."""
    text = SECTION_RE.sub(lambda m: m.group(1) + render_section(m.group("cmd")) + m.group(4),
                          text)
    blocks = iter(render_sessions(session_bodies(text)))
    return SESSION_RE.sub(lambda m: m.group(1) + next(blocks) + m.group(3), text)


def sections(text: str) -> dict[str, str]:
    """Command -> the body a README section holds now."""
    return {m.group("cmd"): m.group("body") for m in SECTION_RE.finditer(text)}


def main() -> int:
    text = README.read_text(encoding="utf-8")
    new = regenerated(text)
    if new != text:
        README.write_text(new, encoding="utf-8")
        print(f"updated {README.name}: " + ", ".join(sections(text)), file=sys.stderr)
    else:
        print(f"{README.name} is up to date", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
