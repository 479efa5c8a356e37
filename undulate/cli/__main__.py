"""``python -m undulate.cli``: the ``undulate`` command."""

from undulate.cli import main

main()
