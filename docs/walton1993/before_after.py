"""Every claim's verdict before and after a rebuild of the Walton report, side by side (issue 37 item 9).

    python docs/walton1993/before_after.py BEFORE.md AFTER.md [> table.md]
    python docs/walton1993/before_after.py eaf77fc:docs/walton1993/report.md out/walton1993/report.md

Each argument is a ``report.md`` (its "Claims" table) or ``COMMIT:PATH`` for one committed in git.  Prints a
markdown table: each claim's number and paper text (shortened), its verdict before and after, and, where
they differ, the measured text and note after (shortened) that say why; the reason in words is the reader's
to add where the table goes (``docs/walton1993/README.md``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def read(source: str) -> str:
    if ":" in source and not Path(source).exists():
        commit, path = source.split(":", 1)
        return subprocess.run(["git", "show", f"{commit}:{path}"], check=True, capture_output=True,
                              text=True).stdout
    return Path(source).read_text()


def claims(text: str) -> dict[int, dict[str, str]]:
    """The rows of the report's claims table by number: claim, test, measured, verdict, note."""
    out: dict[int, dict[str, str]] = {}
    inside = False
    for line in text.splitlines():
        if line.startswith("| # | claim"):
            inside = True
            continue
        if inside and not line.startswith("|"):
            break
        if inside and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
            if len(cells) >= 5 and cells[0].isdigit():
                out[int(cells[0])] = dict(zip(("claim", "test", "measured", "verdict", "note"), cells[1:],
                                              strict=False))
    return out


def short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3].rstrip() + "..."


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    before, after = (claims(read(a)) for a in argv)
    if not before or not after:
        print("no claims table found in " + " or ".join(a for a, c in zip(argv, (before, after), strict=True)
                                                         if not c), file=sys.stderr)
        return 2
    rows = ["| # | claim | before | after | after: measured (and note), where it changed |", "|---|---|---|---|---|"]
    for i in sorted(set(before) | set(after)):
        b, a = before.get(i, {}), after.get(i, {})
        why = "" if b.get("verdict") == a.get("verdict") else short(
            a.get("measured", "") + (f" -- {a['note']}" if a.get("note") else ""), 400)
        rows.append(f"| {i} | {short(a.get('claim') or b.get('claim', ''), 70)} | {b.get('verdict', '-')} | "
                    f"{a.get('verdict', '-')} | {why} |")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
