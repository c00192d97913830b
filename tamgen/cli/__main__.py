"""``python -m tamgen.cli``: the command line, as the ``tamgen`` script runs it."""

from . import main

main()
