"""``python -m chuteflow.sweep CASE_DIR``: the process that runs one case of a sweep;
``python -m chuteflow.sweep --ensemble CASE_DIR...``: one process that runs many, their GPU steps batched."""

import sys

from .case import case_main, ensemble_main

if len(sys.argv) >= 3 and sys.argv[1] == "--ensemble":
    sys.exit(ensemble_main(sys.argv[2:]))
if len(sys.argv) != 2:
    print("usage: python -m chuteflow.sweep CASE_DIR | --ensemble CASE_DIR...", file=sys.stderr)
    sys.exit(2)
sys.exit(case_main(sys.argv[1]))
