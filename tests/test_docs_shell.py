"""Every shell command of README.md and the manual (docs/) runs as a user would type it, with bash, in the
order of its page.

Each page's ```bash / ```sh / ```shell / ```console blocks are split into their commands (continuation lines
joined, comments stripped, ``&&`` and ``;`` separating commands, a console block's ``$ `` lines only); a
command that repeats one given earlier on its page word for word is that same step and runs once.  The
commands of a page run one after the other in a fresh working directory that holds the checkout's files
(``examples/``, ``benchmarks/``, ``docs/`` ... linked), with ``HOME`` in the test's own folder (so ``~/...``
is never the user's) and the shared numba kernel cache.  A ``chuteflow run`` or ``chuteflow resume`` is cut
short the way its command line allows, ``--set run.duration=...`` appended (``SHORT`` per run, a resume going
``SHORT`` beyond where its run ended), and must end at that time with its ``summary.json`` written; a
command whose purpose is a file (``plot``, ``contacts``, ``verify``, ``reproduce``, ``sweep``, ``rheology``,
a ``> file`` redirect) must have written it.

Every command runs, in the default tier, except those listed here, each with its reason:

- ``NOT_RUN``: what no test can run (an install, the test suite itself, a GPU, a cluster, hours of study);
- ``ELSEWHERE``: the same command, word for word, run on another page or by another test (named);
- ``SLOW``: run only with ``python -m pytest -m slow``, where each such page runs in full; the reason says
  what of it the default tier runs (the same case or command elsewhere), or that it runs nothing of it.

The keys are ``"PAGE: COMMAND"``; a key that names no command of its page fails, so the tables cannot go
stale, and a command a later one needs (its run directory) cannot be left out while the later one runs.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .test_docs import FENCE, SHELL
from .test_docs_snippets import PAGES

ROOT = Path(__file__).resolve().parents[1]
#: simulated time of a shortened ``chuteflow run`` (s; the config's own time unit where it has one)
SHORT = 0.005
#: a hang guard per command (s), not a speed target
TIMEOUT = 1200

#: commands no test runs, and why
NOT_RUN = {
    "README.md: pip install -e .": "installs into the environment the tests run in (CI installs first, .ci/run)",
    "README.md: pip install -e '.[test]'": "installs into the environment the tests run in",
    "README.md: python -m pytest": "the test suite itself, of which this test is part",
    "README.md: chuteflow sweep examples/sweeps/roughness.toml --out out/roughness":
        "six cases of 2000 sqrt(d/g) each (hours); a sweep file's durations have no command-line override",
    "README.md: chuteflow reproduce walton1993 --out ~/chuteflow-studies/walton1993-full":
        "the full study, hours",
    "README.md: pip install -e '.[docs]'": "installs into the environment the tests run in",
    "docs/contributing.md: pip install -e '.[test,docs]'": "installs into the environment the tests run in",
    "docs/contributing.md: python -m pytest": "the test suite itself, of which this test is part",
    "docs/contributing.md: pip install -e '.[docs]'": "installs into the environment the tests run in",
    "docs/contributing.md: mkdocs serve": "a live server that runs until it is stopped",
    "docs/examples.md: chuteflow sweep examples/sweeps/roughness.toml --out ~/chuteflow-studies/roughness":
        "six cases of 2000 sqrt(d/g) each (hours)",
    "docs/index.md: pip install -e .": "installs into the environment the tests run in",
    "docs/index.md: pip install -e '.[test]'": "installs into the environment the tests run in",
    "docs/index.md: pip install -e '.[docs]'": "installs into the environment the tests run in",
    "docs/index.md: chuteflow sweep examples/sweeps/roughness.toml --out out/roughness":
        "six cases of 2000 sqrt(d/g) each (hours)",
    "docs/index.md: chuteflow reproduce walton1993 --out ~/chuteflow-studies/walton1993-full":
        "the full study, hours",
    "docs/performance.md: python benchmarks/vs_lammps.py --beds chute --seeds 3":
        "needs LAMMPS (the bench extra, not the test one) and a 32,000-sphere bed (minutes)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 500 --taus 0.1 0.3 1 --no-stationary":
        "500 realisations per relaxation time (hours; the page is its output)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 500 --taus 3":
        "500 realisations (hours; the page is its output)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 500 --taus 10 --no-stationary":
        "500 realisations (hours; the page is its output)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 100 --taus 0.3 3 --no-stationary "
    "--amplitude -0.3": "100 realisations per row (minutes; the page is its output)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 100 --taus 0.3 3 --tau-int 0.5":
        "300 realisations (tens of minutes; the page is its output)",
    "docs/steady_power.md: python benchmarks/steady_power.py --realisations 200 --taus 0.3 --no-stationary "
    "--tau-int 0.5 --duration 80 --seed 7": "200 realisations of 80 s (tens of minutes; the page is its output)",
    "docs/guide/gpu.md: chuteflow run --set run.engine=gpu --out out/gpu": "needs an NVIDIA GPU",
    "docs/guide/gpu.md: chuteflow resume out/gpu --set run.engine=cpu": "continues the GPU run of the line before",
    "docs/guide/gpu.md: bash benchmarks/gpu_wheels.sh": "downloads wheels (a network)",
    "docs/guide/gpu.md: bash benchmarks/gpu_check.sh": "the device check, on a GPU machine",
    "docs/guide/gpu.md: chuteflow sweep my-sweep.toml --ensemble": "needs an NVIDIA GPU (and the reader's sweep file)",
    "docs/guide/gpu.md: chuteflow reproduce walton1993 --ensemble --out out/walton1993-gpu": "needs an NVIDIA GPU",
    "docs/guide/rheology.md: chuteflow rheology out/fig2/cases/* --out rheology.nc --base-margin 2 --top-margin 2":
        "reads the steady cases of the sweeps page's fig2 sweep",
    "docs/guide/sweeps.md: chuteflow sweep fig2.toml --workers 2 --out out/fig2":
        "the page's sweep file (fig2.toml, with the reader's base.toml): 60 runs of the base case",
    "docs/guide/sweeps.md: dask scheduler --port 8786 --scheduler-file ~/dask-scheduler.json":
        "a Dask scheduler, a server that runs until it is stopped",
    "docs/guide/sweeps.md: NUMBA_NUM_THREADS=4 dask worker tcp://HEAD:8786 --nworkers 4 --nthreads 1 "
    "--memory-limit 0": "a Dask worker on a compute node of a cluster",
    "docs/guide/sweeps.md: chuteflow sweep fig2.toml --scheduler tcp://HEAD:8786 --out /shared/studies/fig2":
        "needs a Dask cluster",
    "docs/studies/roughness.md: chuteflow sweep examples/sweeps/roughness.toml --out ~/chuteflow-studies/roughness":
        "six cases of 2000 sqrt(d/g) each (hours)",
    "docs/studies/roughness.md: python docs/roughness/roughness.py ~/chuteflow-studies/roughness > roughness.md":
        "reads the finished sweep of the line before",
    "docs/studies/silbert2001.md: chuteflow reproduce silbert2001 --out ~/chuteflow-studies/silbert2001-full":
        "the full study, hours",
    "docs/studies/walton1993.md: chuteflow reproduce walton1993 --out ~/chuteflow-studies/walton1993-full":
        "the full study, hours",
    "docs/studies/walton1993.md: chuteflow reproduce walton1993 --out ~/chuteflow-studies/walton1993-full "
    "--report-only --deep docs/walton1993/deep/runs": "reports on the full study of the line before (the report "
    "with the deep runs: tests/test_reproduce_deep.py)",
}
_WALTON_QUICK = "tests/test_slow.py::test_quick_reproduction_of_walton1993"
#: commands run word for word on another page (where they are run) or by a test (``FILE::FUNCTION``)
ELSEWHERE = {
    "README.md: chuteflow reproduce walton1993 --quick": _WALTON_QUICK,
    "README.md: mkdocs build --strict": "tests/test_docs.py::test_the_manual_builds_with_warnings_as_errors",
    "docs/contributing.md: mkdocs build --strict":
        "tests/test_docs.py::test_the_manual_builds_with_warnings_as_errors",
    "docs/examples.md: chuteflow run examples/hertz_mindlin.toml --out out/hertz": "README.md",
    "docs/index.md: chuteflow run --out out/default": "README.md",
    "docs/index.md: chuteflow run --set run.duration=2 --out out/first": "README.md",
    "docs/index.md: chuteflow run --set contact.friction=0.5 --set chute.angle=20 --out out/mu05": "README.md",
    "docs/index.md: chuteflow run examples/hertz_mindlin.toml --out out/hertz": "README.md",
    "docs/index.md: chuteflow reproduce walton1993 --quick": _WALTON_QUICK,
    "docs/guide/configuration.md: chuteflow run --set contact.friction=0.5 --set chute.angle=20 --out out/mu05":
        "README.md",
    "docs/studies/silbert2001.md: chuteflow reproduce silbert2001 --quick":
        "tests/test_slow.py::test_quick_reproduction_of_silbert2001",
    "docs/studies/walton1993.md: chuteflow reproduce walton1993 --quick":
        _WALTON_QUICK,
}
_EXAMPLE = ("an example with contact laws of its own (a cold kernel cache compiles them, 15-25 s); the default "
            "tier runs README.md's hertz_mindlin example")
#: commands run only in the slow tier, each page of them in full
SLOW = {
    "docs/examples.md: chuteflow run examples/base_case.toml --out out/base":
        "the built-in default case, which README.md's runs give the default tier",
    "docs/examples.md: chuteflow run examples/drake_2d.toml --out out/drake": _EXAMPLE,
    "docs/examples.md: chuteflow run examples/polydisperse.toml --out out/poly": _EXAMPLE,
    "docs/examples.md: chuteflow run examples/silbert_rough_base.toml --out out/silbert": _EXAMPLE,
    "docs/examples.md: chuteflow run examples/two_materials.toml --out out/two-materials": _EXAMPLE,
    "docs/guide/running.md: chuteflow run":
        "the built-in default case, as README.md's chuteflow run --out out/default (default tier)",
    "docs/guide/running.md: chuteflow resume out/mu05 --set run.duration=80":
        "a resume to new limits, as the page's first resume (default tier)",
    "docs/guide/running.md: chuteflow resume out/mu05 --set run.averaging=10 --set run.averaging_samples=20":
        "a resume to new limits, as the page's first resume (default tier)",
    "docs/guide/running.md: chuteflow verify --json verify.json --plots verify-plots":
        "every check through the engine (12 s); tests/test_verify.py runs the checks and this command line "
        "in the default tier",
    "docs/performance.md: python benchmarks/startup.py --fresh-cache":
        "a cold start in an empty kernel cache (compiles every kernel: minutes); a benchmark, nothing of it in "
        "the default tier",
    "docs/performance.md: python benchmarks/study_case.py --depths 40 --adaptive 0.4":
        "a benchmark of 4,000 spheres (minutes), nothing of it in the default tier",
    "docs/performance.md: python benchmarks/polydisperse.py":
        "a benchmark of 2,000 spheres (minutes), nothing of it in the default tier",
}
#: pages whose commands are the developer's and run at the root of the checkout itself (ruff checks its files)
IN_CHECKOUT = {"docs/contributing.md"}
#: the checkout's entries that are not a fresh clone's (build outputs, caches, runs)
NOT_CHECKOUT = {".git", "out", "runs", "site", "build", "dist", ".venv"}


# ---- the commands ------------------------------------------------------------------------------------
def _scan(text: str):
    """(index, character, quoted) for each character of one shell line, quoting as bash does."""
    quote, escaped = None, False
    for i, ch in enumerate(text):
        if escaped:
            escaped = False
            yield i, ch, True
        elif ch == "\\" and quote != "'":
            escaped = True
            yield i, ch, True
        elif quote:
            if ch == quote:
                quote = None
            yield i, ch, True
        elif ch in "'\"":
            quote = ch
            yield i, ch, True
        else:
            yield i, ch, False


def _strip_comment(line: str) -> str:
    for i, ch, quoted in _scan(line):
        if ch == "#" and not quoted and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


def _split_commands(line: str) -> list[str]:
    """A line's commands, split at ``&&`` and ``;`` outside quotes."""
    out, start, skip = [], 0, False
    chars = list(_scan(line))
    for k, (i, ch, quoted) in enumerate(chars):
        if skip:
            skip = False
            continue
        if quoted:
            continue
        if ch == ";" or (ch == "&" and k + 1 < len(chars) and chars[k + 1][1] == "&" and not chars[k + 1][2]):
            out.append(line[start:i])
            start = i + (1 if ch == ";" else 2)
            skip = ch == "&"
    out.append(line[start:])
    return [c.strip() for c in out if c.strip()]


def _squash(cmd: str) -> str:
    """Runs of blanks outside quotes as one space (a continued line's indent, a comment's alignment)."""
    out, blank = [], False
    for _, ch, quoted in _scan(cmd):
        if ch.isspace() and not quoted:
            blank = True
            continue
        if blank and out:
            out.append(" ")
        out.append(ch)
        blank = False
    return "".join(out)


def block_commands(body: str, lang: str) -> list[str]:
    """The commands of one shell block: continuation lines joined, comments stripped."""
    lines = body.splitlines()
    if lang == "console":
        lines = [ln[2:] for ln in lines if ln.startswith("$ ")]
    joined, acc = [], ""
    for raw in lines:
        text = _strip_comment(raw)
        if text.endswith("\\"):
            acc += text[:-1] + " "
            continue
        joined.append(acc + text)
        acc = ""
    if acc:
        joined.append(acc)
    return [_squash(c) for line in joined for c in _split_commands(line)]


def page_commands(page: Path) -> list[str]:
    """The page's commands in order; one repeated word for word is the step already given, run once."""
    out: list[str] = []
    for m in FENCE.finditer(page.read_text(encoding="utf-8")):
        if m["lang"] in SHELL:
            out += [c for c in block_commands(m["body"], m["lang"]) if c not in out]
    return out


def _rel(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


def commands() -> dict[str, list[str]]:
    return {_rel(p): page_commands(p) for p in PAGES}


def _key(page: str, cmd: str) -> str:
    return f"{page}: {cmd}"


def _runs(key: str, slow: bool) -> bool:
    return key not in NOT_RUN and key not in ELSEWHERE and (slow or key not in SLOW)


# ---- what a command is, and what it should leave ---------------------------------------------------------
def _tokens(cmd: str) -> list[str]:
    """The command's words, the environment assignments in front of it left out."""
    words = shlex.split(cmd)
    while words and re.match(r"^[A-Za-z_]\w*=", words[0]):
        words.pop(0)
    return words


def _chuteflow(cmd: str) -> tuple[str | None, list[str]]:
    """(subcommand, its arguments) of a chuteflow command, (None, []) for any other."""
    words = _tokens(cmd)
    if words[:1] == ["chuteflow"]:
        rest = words[1:]
    elif words[:3] == ["python", "-m", "chuteflow"]:
        rest = words[3:]
    else:
        return None, []
    return (rest[0], rest[1:]) if rest else (None, [])


def _parse(args: list[str]) -> tuple[list[str], dict[str, str]]:
    """(positional arguments, {option: value}); a flag's value is ''."""
    flags = {"--quiet", "--overwrite", "--quick", "--report-only", "--ensemble"}
    pos, opts, i = [], {}, 0
    while i < len(args):
        a = args[i]
        if a.startswith("--") and "=" in a:
            name, value = a.split("=", 1)
            opts[name] = value
        elif a.startswith("-") and a not in flags and i + 1 < len(args):
            opts[a] = args[i + 1]
            i += 1
        elif a.startswith("-"):
            opts[a] = ""
        else:
            pos.append(a)
        i += 1
    return pos, opts


def _creates(cmd: str) -> list[str]:
    """The run directories and files a command makes (as written on its line; a resume only adds to one)."""
    sub, args = _chuteflow(cmd)
    pos, opts = _parse(args)
    if sub == "run":
        return [opts.get("--out", "out")]
    if sub in {"sweep", "reproduce", "rheology"} and "--out" in opts:
        return [opts["--out"]]
    if sub == "verify":
        return [opts[o] for o in ("--json", "--plots") if o in opts]
    m = re.search(r">\s*(\S+)\s*$", cmd)
    return [m.group(1)] if m else []


def _append(cmd: str, words: str) -> str:
    """``cmd`` with ``words`` added to its own arguments (before a pipe or a redirection, if it has one)."""
    end = next((i for i, ch, quoted in _scan(cmd) if ch in "|<>&" and not quoted), len(cmd))
    return f"{cmd[:end].rstrip()} {words}{' ' + cmd[end:] if end < len(cmd) else ''}"


def _norm(path: str) -> str:
    return os.path.normpath(path)


def _path(path: str, cwd: Path, home: Path) -> Path:
    if path == "~" or path.startswith("~/"):
        return home / path[2:]
    return cwd / path


class _Page:
    """One page's commands run in order in one working directory."""

    def __init__(self, page: str, tmp_path: Path):
        import matplotlib
        import numba

        import chuteflow  # noqa: F401  (sets numba's cache folder to the sources' hash)

        self.page = page
        self.home = tmp_path / "home"
        self.home.mkdir()
        if page in IN_CHECKOUT:
            self.cwd = ROOT
        else:
            self.cwd = tmp_path / "work"
            self.cwd.mkdir()
            for entry in ROOT.iterdir():
                if entry.name not in NOT_CHECKOUT and not entry.name.startswith(".") \
                        and not entry.name.endswith(".egg-info"):
                    os.symlink(entry, self.cwd / entry.name)
        bindir = str(Path(sys.executable).parent)
        self.env = {**os.environ, "HOME": str(self.home), "NUMBA_CACHE_DIR": numba.config.CACHE_DIR,
                    "MPLCONFIGDIR": matplotlib.get_cachedir(), "RUFF_CACHE_DIR": str(tmp_path / "ruff-cache"),
                    "PATH": bindir + os.pathsep + os.environ.get("PATH", "")}
        self.ends: dict[str, float] = {}  # run directory -> the simulated time its last command ended at

    def run(self, cmd: str) -> None:
        sub, args = _chuteflow(cmd)
        line, target, where = cmd, None, None
        if sub in {"run", "resume"}:
            pos, opts = _parse(args)
            where = _norm(opts.get("--out", "out") if sub == "run" else pos[0])
            target = float(f"{self.ends.get(where, 0.0) + SHORT:.6g}") if sub == "resume" else SHORT
            line = _append(cmd, f"--set run.duration={target:g}")
        if sub is not None:
            assert shutil.which("chuteflow", path=self.env["PATH"]), "chuteflow is not installed: pip install -e ."
        t0 = time.time() - 1.0
        proc = subprocess.run(["bash", "-o", "pipefail", "-c", line], cwd=self.cwd, env=self.env,
                              capture_output=True, text=True, timeout=TIMEOUT)
        said = (proc.stdout[-3000:] + proc.stderr[-3000:]).strip()
        assert proc.returncode == 0, f"{self.page}: `{line}` exited with status {proc.returncode}:\n{said}"
        if target is not None:
            file = _path(where, self.cwd, self.home) / "summary.json"
            assert file.is_file() and file.stat().st_mtime >= t0, f"{self.page}: `{line}` did not write {file}"
            summary = json.loads(file.read_text())
            assert summary["stop_reason"] == "duration", (line, summary["stop_reason"])
            assert abs(summary["simulated_time"] - target) <= 1.01 * summary["dt"], \
                f"{self.page}: `{line}` ended at simulated_time {summary['simulated_time']}, not {target}"
            self.ends[where] = summary["simulated_time"]
        for path in self._expected(sub, args, cmd):
            assert path.exists() and path.stat().st_mtime >= t0, f"{self.page}: `{line}` did not write {path}"

    def _expected(self, sub: str | None, args: list[str], cmd: str) -> list[Path]:
        """The files a command is there to write (beyond run and resume's summary, checked above)."""
        pos, opts = _parse(args)
        p = lambda s: _path(s, self.cwd, self.home)  # noqa: E731
        if sub == "plot":
            return [p(pos[0]) / "timeseries.png"]
        if sub == "contacts":
            if "--out" in opts:
                return [p(opts["--out"])]
            found = sorted(p(pos[0]).glob("contacts.*.lammpstrj"), key=lambda f: f.stat().st_mtime)
            return found[-1:] or [p(pos[0]) / "contacts.STEP.lammpstrj"]
        if sub == "verify":
            pngs = [next(p(opts["--plots"]).glob("*.png"), p(opts["--plots"]) / "*.png")] if "--plots" in opts else []
            return ([p(opts["--json"])] if "--json" in opts else []) + pngs
        if sub == "reproduce":
            out = opts.get("--out") or f"out/{pos[0]}{'-quick' if '--quick' in opts else ''}"
            return [p(out) / "report.md"]
        if sub == "sweep":
            return [p(opts["--out"]) / "sweep.csv"] if "--out" in opts else []
        if sub == "rheology":
            return [p(opts.get("--out", "rheology.nc"))]
        m = re.search(r">\s*(\S+)\s*$", cmd)
        return [p(m.group(1))] if m else []


# ---- the tables ------------------------------------------------------------------------------------------
def test_the_commands_are_found_and_split():
    cmds = commands()
    assert sum(map(len, cmds.values())) > 50
    assert cmds["README.md"][:2] == ["pip install -e .", "chuteflow run --out out/default"]  # split at &&
    assert "chuteflow run --out out/default" not in cmds["README.md"][2:]  # given again in "A first run"
    assert block_commands("a --x 'b # c' \\\n  --y \"d;e\"  # a comment\nf; g && h  # i\n", "bash") == \
        ["a --x 'b # c' --y \"d;e\"", "f", "g", "h"]
    assert block_commands("$ chuteflow plot out/x\nwrote out/x/fig1.png\n", "console") == ["chuteflow plot out/x"]
    assert _append("chuteflow run --out o | tee 'a|b' > log", "--set x=1") == \
        "chuteflow run --out o --set x=1 | tee 'a|b' > log"
    assert _append("chuteflow run --set 'a=\"|\"'", "--set x=1") == "chuteflow run --set 'a=\"|\"' --set x=1"


def test_every_table_names_a_real_command_and_each_command_one_fate():
    keys = {_key(page, c) for page, cmds in commands().items() for c in cmds}
    for name, table in (("NOT_RUN", NOT_RUN), ("ELSEWHERE", ELSEWHERE), ("SLOW", SLOW)):
        stale = sorted(set(table) - keys)
        assert not stale, f"{name} names commands no page has (changed or removed?):\n" + "\n".join(stale)
    assert not set(NOT_RUN) & set(ELSEWHERE) and not set(NOT_RUN) & set(SLOW) and not set(ELSEWHERE) & set(SLOW)
    assert all(reason.strip() for reason in [*NOT_RUN.values(), *SLOW.values()])


def test_a_command_run_elsewhere_is_run_there_word_for_word():
    cmds = commands()
    for key, where in ELSEWHERE.items():
        page, cmd = key.split(": ", 1)
        if "::" in where:
            file, func = where.split("::")
            source = (ROOT / file).read_text(encoding="utf-8")
            assert f"def {func}(" in source, f"{key}: {where} does not exist"
            sub, args = _chuteflow(cmd)
            words = [w for w in ([sub] if sub else []) + (args if sub else _tokens(cmd)) if w != "--out"]
            missing = [w for w in words if f'"{w}"' not in source and f"'{w}'" not in source]
            assert not missing, f"{key}: {file} does not run it (no {missing})"
        else:
            assert cmd in cmds[where], f"{key}: {where} has no such command"
            assert _runs(_key(where, cmd), slow=False), f"{key}: {where} does not run it in the default tier"


@pytest.mark.parametrize("slow", [False, True], ids=["default tier", "slow tier"])
def test_no_command_that_runs_needs_one_left_out(slow):
    """A left-out command's run directory or file is no argument of a later command that runs."""
    for page, cmds in commands().items():
        left_out: set[str] = set()
        for cmd in cmds:
            if not _runs(_key(page, cmd), slow):
                left_out |= {_norm(o) for o in _creates(cmd)}
                continue
            sub, args = _chuteflow(cmd)
            used = {_norm(a) for a in (args if sub else _tokens(cmd)[1:]) if not a.startswith("-")}
            assert not used & left_out, f"{page}: `{cmd}` needs {used & left_out}, which no command runs"


def test_a_command_that_fails_or_leaves_no_output_fails_its_page(tmp_path):
    """The checks can fail: an exit status, a run that did not end at its cut, a file not written (a stand-in
    ``chuteflow`` on the PATH that writes a summary of 1 s of simulated time and nothing else)."""
    page = _Page("docs/guide/running.md", tmp_path)
    page.run("echo a note > note.txt")
    assert (page.cwd / "note.txt").read_text() == "a note\n"
    with pytest.raises(AssertionError, match="exited with status 1"):
        page.run("false")
    with pytest.raises(AssertionError, match="exited with status 1"):
        page.run("false | true")  # a pipe fails with any of its commands
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "chuteflow").write_text("#!/bin/sh\nmkdir -p out/x && echo '{\"stop_reason\": \"duration\", "
                                    "\"simulated_time\": 1.0, \"dt\": 1e-6}' > out/x/summary.json\n")
    (fake / "chuteflow").chmod(0o755)
    page.env["PATH"] = f"{fake}{os.pathsep}{page.env['PATH']}"
    with pytest.raises(AssertionError, match="simulated_time"):
        page.run("chuteflow run --out out/x")
    with pytest.raises(AssertionError, match="did not write"):
        page.run("chuteflow plot out/x")
    with pytest.raises(AssertionError, match="did not write"):
        page.run("chuteflow run --out out/y")


def test_home_is_the_tests_own_and_the_checkout_is_linked(tmp_path):
    page = _Page("docs/guide/running.md", tmp_path)
    page.run("touch ~/docs-shell-probe && test -f examples/base_case.toml && test ! -e out")
    assert (tmp_path / "home" / "docs-shell-probe").is_file() and not (Path.home() / "docs-shell-probe").exists()
    assert (page.cwd / "examples").resolve() == ROOT / "examples"


# ---- running them ----------------------------------------------------------------------------------------
def _params(slow: bool):
    for page, cmds in commands().items():
        keys = [_key(page, c) for c in cmds]
        if slow and not any(k in SLOW for k in keys):
            continue
        if any(_runs(k, slow) for k in keys):
            yield pytest.param(page, id=page, marks=[pytest.mark.slow] if slow else [])


def _run_page(page: str, tmp_path: Path, slow: bool) -> None:
    runner = _Page(page, tmp_path)
    for cmd in commands()[page]:
        if _runs(_key(page, cmd), slow):
            runner.run(cmd)


@pytest.mark.parametrize("page", list(_params(slow=False)))
def test_a_pages_commands_run(page, tmp_path):
    _run_page(page, tmp_path, slow=False)


@pytest.mark.parametrize("page", list(_params(slow=True)))
def test_a_pages_commands_run_in_full(page, tmp_path):
    _run_page(page, tmp_path, slow=True)
