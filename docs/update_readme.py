"""Regenerate the README's sections that show real command output (``make readme``).

A generated section sits between two HTML comments, invisible on GitHub::

    <!-- generated: tamgen models -->
    ```
    $ tamgen models
    ...the real output...
    ```
    <!-- end generated -->

``tests/test_readme.py`` fails when a section differs from what the command
prints now, so the README cannot drift from the tool (e.g. when a model is added).
"""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION_RE = re.compile(
    r"(<!-- generated: (?P<cmd>[^>]*?) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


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


def regenerated(text: str) -> str:
    """``text`` with every generated section refreshed."""
    return SECTION_RE.sub(lambda m: m.group(1) + render_section(m.group("cmd")) + m.group(4),
                          text)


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
