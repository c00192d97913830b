"""Running the real command line in a test: exit code, stdout, stderr; one-line errors."""

from __future__ import annotations

import pytest

from tamgen.cli import main


def run(argv, capsys) -> tuple[int, str, str]:
    """``tamgen ARGV`` in this process (paths may be Path objects)."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def one_line(err: str) -> str:
    """The single ``tamgen: error:`` line of ``err`` (fails on anything more)."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("tamgen: error: ") and "Traceback" not in err
    return lines[0]
