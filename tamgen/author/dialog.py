"""The Save folder dialog: a native folder chooser, so the folder comes from the user, not the page.

The page can only ask for the dialog; the path the user picks there goes
straight to the server.  The dialog runs in a child process (Tk wants its own
main thread), and where there is no display or no Tk, the page says to start
``tamgen author --save-dir DIR`` instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ..errors import ParameterError

_ASK = """
import tkinter, tkinter.filedialog
root = tkinter.Tk(); root.withdraw(); root.attributes("-topmost", True)
print(tkinter.filedialog.askdirectory(title="tamgen author: save packs and exports into",
                                      mustexist=True) or "")
"""
NO_DIALOG = ("no folder dialog on this machine ({why}); start tamgen author with "
             "--save-dir DIR to name the folder saves go into")


def choose_folder(timeout: float = 600.0) -> Path | None:
    """The folder the user picks in a native dialog, or None when they cancel.

    Raises
    ------
    ParameterError
        There is no display or no Tk to show a dialog with.
    """
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise ParameterError(NO_DIALOG.format(why="no display"))
    try:
        done = subprocess.run([sys.executable, "-c", _ASK], capture_output=True, text=True,
                              timeout=timeout, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ParameterError(NO_DIALOG.format(why=type(exc).__name__)) from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["Tk failed"])[-1][:100]
        raise ParameterError(NO_DIALOG.format(why=last))
    chosen = done.stdout.strip()
    if not chosen:
        return None
    folder = Path(chosen)
    if not folder.is_dir():
        raise ParameterError(f"{folder} is not a folder; choose an existing folder")
    return folder
