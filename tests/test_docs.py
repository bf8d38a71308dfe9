"""The manual: its generated references cover the code, its links resolve, its snippets are valid.

The checks of the pages' content need only chuteflow itself (they run in the default tier); building the
manual (``mkdocs build --strict``) needs the ``docs`` extra and is skipped, saying so, without it.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: the manual's own pages (not the studies' records, which their code writes): their Python must compile
MANUAL_PAGES = sorted(
    [ROOT / "README.md", DOCS / "index.md", DOCS / "examples.md", DOCS / "performance.md", DOCS / "contributing.md"]
    + list((DOCS / "guide").glob("*.md")) + list((DOCS / "physics").glob("*.md"))
    + list((DOCS / "studies").glob("*.md")) + list((DOCS / "reference").glob("*.md"))
)
#: every Markdown file whose links and shell snippets are checked
ALL_PAGES = sorted([ROOT / "README.md", *DOCS.rglob("*.md")])

FENCE = re.compile(r"^(?P<indent> *)```(?P<lang>[\w+-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```", re.S | re.M)
SHELL = {"bash", "sh", "shell", "console"}


def _gen():
    """docs/gen_reference.py as a module (imported, it writes nothing)."""
    spec = importlib.util.spec_from_file_location("gen_reference", DOCS / "gen_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _blocks(path: Path, langs: set[str]) -> list[str]:
    return [m["body"] for m in FENCE.finditer(path.read_text(encoding="utf-8")) if m["lang"] in langs]


def _prose(text: str) -> str:
    """The text without fenced blocks and code spans (where a link is only an example)."""
    text = FENCE.sub("", text)
    return re.sub(r"`[^`\n]*`", "", text)


# ---- the generated references ------------------------------------------------------------------------
def test_config_reference_lists_every_field_of_config_in_its_section():
    from pydantic import BaseModel

    from chuteflow.config import Config

    text = _gen().config_reference()
    sections = {}
    for block in re.split(r"^## ", text, flags=re.M)[1:]:
        key = re.search(r"\{#(\w+)\}", block.splitlines()[0]).group(1)
        sections[key] = block
    for name, field in Config.model_fields.items():
        ann = field.annotation
        args = getattr(ann, "__args__", ())
        model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else args[-1]
        assert issubclass(model, BaseModel), name
        assert name in sections, f"no section for [{name}] in the configuration reference"
        for sub in model.model_fields:
            assert re.search(rf"^\| `{sub}` \|", sections[name], re.M), f"{name}.{sub} missing from its section"


def test_config_reference_rows_have_type_default_and_description():
    text = _gen().config_reference()
    rows = [line for line in text.splitlines() if re.match(r"^\| `\w+` \|", line)]
    assert len(rows) > 100
    for row in rows:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        assert len(cells) == 6, row
        name, kind, default, _unit, _allowed, description = cells
        assert kind and default and description, row


def test_config_reference_states_ranges_and_choices_from_the_schema():
    text = _gen().config_reference()
    assert re.search(r"^\| `restitution` \| float \| `0.85` \|  \| 0 < x <= 1 \|", text, re.M)
    assert re.search(r"^\| `angle` \| float \| `17.0` \| deg \| 0 <= x < 90 \|", text, re.M)
    assert '`"walton-braun"`, `"linear"`, `"hertz"`' in text


def test_cli_reference_has_every_command_and_option():
    gen = _gen()
    text = gen.cli_reference()
    for name, cmd in gen.cli_commands().items():
        assert f"## `chuteflow {name}`" in text
        section = text.split(f"## `chuteflow {name}`", 1)[1].split("\n## ", 1)[0]
        for p in cmd.params:
            for opt in p.opts:
                shown = opt if opt.startswith("-") else opt.upper()
                assert f"`{shown}`" in section, f"chuteflow {name}: {opt} missing"


# ---- links -------------------------------------------------------------------------------------------
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def _links(path: Path) -> list[str]:
    return [m.group(1) for m in LINK.finditer(_prose(path.read_text(encoding="utf-8")))]


def test_internal_links_resolve_to_files():
    generated = {(DOCS / p).resolve() for p in _gen().GENERATED}
    broken = []
    for page in ALL_PAGES:
        for target in _links(page):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue  # a URL, a mail address, an anchor on the same page
            path = (page.parent / target.split("#", 1)[0]).resolve()
            if not (path.exists() or path in generated):
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken, "links to missing files:\n" + "\n".join(broken)


def test_the_navigation_names_existing_pages():
    generated = set(_gen().GENERATED)
    pages = re.findall(r"^\s*-\s+(?:[^:\n]+:\s+)?([\w./-]+\.md)\s*$", (ROOT / "mkdocs.yml").read_text(), re.M)
    assert len(pages) > 20
    missing = [p for p in pages if not (DOCS / p).exists() and p not in generated]
    assert not missing, f"mkdocs.yml's nav names missing pages: {missing}"


def test_the_readme_points_into_the_manual_and_keeps_its_two_commands():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 150
    assert lines[3].startswith("pip install -e . && chuteflow run --out out/default")
    assert lines[4].startswith("pip install -e '.[test]' && python -m pytest ")
    assert "mkdocs build --strict" in "\n".join(lines)
    assert {"docs/index.md", "docs/guide/outputs.md", "docs/guide/sweeps.md"} <= set(_links(ROOT / "README.md"))


def test_the_citation_file_names_this_version_and_the_readme_points_to_it():
    import tomllib

    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    cff = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M) and re.search(rf"^version: {re.escape(version)}$", cff, re.M)
    assert "doi: 10.1103/PhysRevE.64.051302" in cff  # Silbert et al. 2001
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "CITATION.cff" in _links(ROOT / "README.md") and f"version = {{{version}}}" in readme


# ---- snippets ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("page", MANUAL_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_python_snippets_compile(page):
    for i, body in enumerate(_blocks(page, {"python", "py"})):
        compile(body, f"{page.relative_to(ROOT)} snippet {i + 1}", "exec")


def _commands(line: str) -> list[list[str]]:
    """The chuteflow invocations of one shell line, each as its tokens after 'chuteflow'."""
    try:
        tokens = shlex.split(line, comments=True)
    except ValueError:
        return []
    out = []
    for i, tok in enumerate(tokens):
        if tok == "chuteflow" or (tok == "-m" and i + 1 < len(tokens) and tokens[i + 1] == "chuteflow"):
            start = i + 1 if tok == "chuteflow" else i + 2
            if tok == "chuteflow" and i > 0 and tokens[i - 1] == "-m":
                continue  # counted at its -m
            rest = []
            for t in tokens[start:]:
                if t in {"&&", "||", ";", "|", ">", ">>", "&"}:
                    break
                rest.append(t)
            out.append(rest)
    return out


def _shell_lines(page: Path) -> list[str]:
    lines = [line for body in _blocks(page, SHELL) for line in body.splitlines()]
    spans = re.findall(r"`((?:python -m )?chuteflow [^`\n]+)`", FENCE.sub("", page.read_text(encoding="utf-8")))
    return lines + spans


def test_shell_snippets_name_only_existing_commands():
    commands = set(_gen().cli_commands())
    unknown = []
    for page in ALL_PAGES:
        for line in _shell_lines(page):
            for rest in _commands(line):
                if rest and not rest[0].startswith("-") and rest[0] not in commands and rest[0] != "COMMAND":
                    unknown.append(f"{page.relative_to(ROOT)}: {line.strip()}")
    assert not unknown, f"commands that chuteflow does not have ({sorted(commands)}):\n" + "\n".join(unknown)


def test_run_snippets_make_valid_configurations():
    """Every `chuteflow run` of the manual's pages, with its config file (where it is one of the repository's)
    and its --set overrides, is a configuration chuteflow accepts."""
    from chuteflow.config import Config

    checked = 0
    for page in MANUAL_PAGES:
        for line in _shell_lines(page):
            for rest in _commands(line):
                if not rest or rest[0] != "run":
                    continue
                args, sets, i = rest[1:], [], 0
                config = None
                while i < len(args):
                    if args[i] == "--set":
                        sets.append(args[i + 1])
                        i += 2
                    elif args[i] in {"--out"}:
                        i += 2
                    elif args[i].startswith("-"):
                        i += 1
                    else:
                        config = args[i]
                        i += 1
                path = ROOT / config if config else None
                Config.from_toml(path if path is not None and path.is_file() else None, sets)
                checked += 1
    assert checked >= 10


# ---- the build ---------------------------------------------------------------------------------------
def test_the_manual_builds_with_warnings_as_errors(tmp_path):
    for module in ("mkdocs", "material", "mkdocstrings", "mkdocs_gen_files"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is not installed: pip install -e '.[docs]' to build and check the manual")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    assert (tmp_path / "reference" / "configuration" / "index.html").is_file()
    assert (tmp_path / "reference" / "cli" / "index.html").is_file()
