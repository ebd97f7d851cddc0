"""``python -m kiricalc`` is the ``kiricalc`` command."""

from .cli import main

main()
