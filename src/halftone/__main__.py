"""``python -m halftone``: the same as the ``halftone`` command."""
from halftone.cli import main

main()
