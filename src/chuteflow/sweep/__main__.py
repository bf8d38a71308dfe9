"""``python -m chuteflow.sweep CASE_DIR``: the process that runs one case of a sweep."""

import sys

from .case import case_main

if len(sys.argv) != 2:
    print("usage: python -m chuteflow.sweep CASE_DIR", file=sys.stderr)
    sys.exit(2)
sys.exit(case_main(sys.argv[1]))
