"""``python -m chuteflow``: the command line, as the ``chuteflow`` script."""

from .cli import main

main()
