"""The documentation runs: every example in docs/ and the README, and the site build.

The rules (docs/development.md, "The examples in the docs are tests"): per page, in a
scratch folder and in the order the page gives them, every ```python block is executed (the
blocks of a page share one namespace); every line of a ```bash / ```console block that
starts with ``cvtlab `` (after ``$ `` in a console block) goes through the command line's
``main()`` and must exit 0, or the code of a trailing ``# exits N``; a line ending in
``# not run: REASON`` is skipped; a block with ``title="FILE"`` is written to FILE first.

Also checked here: the README's size and its two commands (separate environments, the test
command being the one .ci/run runs), that the docs hold no text meant for the team and no
links outside the repository, that every docs section the code's docstrings cite exists,
the generated blocks, and ``mkdocs build --strict``.
"""

from __future__ import annotations

import glob
import importlib.util
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
README = REPO / "README.md"
PAGES = sorted(DOCS.rglob("*.md")) + [README]
SHELL = {"bash", "console", "shell", "sh"}
FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})(?P<info>[^`]*)$")
README_LIMIT = 12_000


@dataclass
class Block:
    lang: str
    title: str | None
    text: str
    line: int  # 1-based line of the opening fence


def blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, in order."""
    found, lines, i = [], path.read_text(encoding="utf-8").splitlines(), 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        indent, fence, info = match["indent"], match["fence"], match["info"].strip()
        lang = info.split()[0].lower() if info else ""
        title = re.search(r'title="([^"]+)"', info)
        body, j = [], i + 1
        while j < len(lines):
            close = FENCE.match(lines[j])
            if close and close["fence"][0] == fence[0] and len(close["fence"]) >= len(fence) \
                    and not close["info"].strip():
                break
            body.append(lines[j][len(indent):] if lines[j].startswith(indent) else lines[j])
            j += 1
        found.append(Block(lang, title[1] if title else None, "\n".join(body) + "\n", i + 1))
        i = j + 1
    return found


def split_comment(line: str) -> tuple[str, str]:
    """``(code, comment)``: a ``#`` outside quotes that starts a word begins the comment."""
    quote = None
    for k, char in enumerate(line):
        if quote:
            if char == quote:
                quote = None
        elif char in "'\"":
            quote = char
        elif char == "#" and (k == 0 or line[k - 1].isspace()):
            return line[:k].rstrip(), line[k + 1:].strip()
    return line.rstrip(), ""


def shell_lines(block: Block) -> list[tuple[int, str]]:
    """The logical command lines of a shell block (continuations joined), with their line."""
    out, pending, start = [], None, 0
    for offset, raw in enumerate(block.text.splitlines()):
        number = block.line + 1 + offset
        if pending is not None:
            text = raw.strip()
        elif block.lang == "console":
            if not raw.startswith("$ "):
                continue  # output
            text, start = raw[2:], number
        else:
            text, start = raw, number
        code, comment = split_comment(text)
        if code.endswith("\\"):
            pending = (pending or "") + code[:-1] + " "
            continue
        out.append((start, (pending or "") + text))
        pending = None
    return out


def cli_commands(block: Block):
    """``(line, argv, expected exit code or None to skip, comment)`` of each cvtlab line."""
    for number, line in shell_lines(block):
        code, comment = split_comment(line)
        if not code.strip().startswith("cvtlab "):
            continue
        expected = 0
        if comment.startswith("not run"):
            assert re.match(r"not run: \S", comment), \
                f"line {number}: say why it is not run ('# not run: REASON')"
            expected = None
        elif match := re.match(r"exits (\d+)", comment):
            expected = int(match[1])
        yield number, shlex.split(code)[1:], expected, comment


def expand_globs(argv: list[str]) -> list[str]:
    out = []
    for arg in argv:
        matches = sorted(glob.glob(arg)) if any(c in arg for c in "*?[") else []
        out.extend(matches or [arg])
    return out


def page_id(path: Path) -> str:
    return str(path.relative_to(REPO))


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_examples_on_the_page_run(page, tmp_path, monkeypatch, capsys):
    from cvtlab.cli.main import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__name__": "__docs__"}
    ran = 0
    for block in blocks(page):
        where = f"{page_id(page)}:{block.line}"
        if block.title:
            (tmp_path / block.title).write_text(block.text, encoding="utf-8")
        if block.lang == "python":
            try:
                exec(compile(block.text, where, "exec"), namespace)
            except Exception as exc:
                raise AssertionError(f"the python block at {where} failed: {exc!r}") from exc
            ran += 1
        elif block.lang in SHELL:
            for number, argv, expected, _ in cli_commands(block):
                if expected is None:
                    continue
                capsys.readouterr()
                code = main(expand_globs(argv))
                seen = capsys.readouterr()
                assert code == expected, (
                    f"{page_id(page)}:{number}: cvtlab {shlex.join(argv)} exited {code}, "
                    f"expected {expected}\n{seen.out[-2000:]}\n{seen.err[-2000:]}")
                ran += 1
    if ran == 0:
        pytest.skip("no runnable examples on this page")


# ---- the rules the examples run by --------------------------------------------------------

def test_block_parser_and_command_lines(tmp_path):
    page = tmp_path / "page.md"
    page.write_text('text\n\n```console\n$ cvtlab check x.toml \\\n      --json   # exits 2\n'
                    'output line\n$ cvtlab log list   # not run: needs a server\n```\n\n'
                    '```toml title="a.toml"\nname = "x"  # a comment\n```\n'
                    '```bash\ncvtlab examples\npython -m pytest\n```\n', encoding="utf-8")
    found = blocks(page)
    assert [(b.lang, b.title, b.line) for b in found] == [
        ("console", None, 3), ("toml", "a.toml", 10), ("bash", None, 13)]
    commands = list(cli_commands(found[0]))
    assert [(n, argv, code) for n, argv, code, _ in commands] == [
        (4, ["check", "x.toml", "--json"], 2), (7, ["log", "list"], None)]
    assert [argv for _, argv, _, _ in cli_commands(found[2])] == [["examples"]]
    assert split_comment('cvtlab x --note "a # b"  # c') == ('cvtlab x --note "a # b"', "c")


# ---- the README ---------------------------------------------------------------------------

def _readme_commands() -> tuple[str, str]:
    lines = [line for b in blocks(README) if b.lang == "bash" for line in b.text.splitlines()
             if line.startswith("python3 -m venv")]
    demo = next(line for line in lines if "cvtlab demo" in line)
    tests = next(line for line in lines if "pytest" in line)
    return demo, tests


def test_readme_is_short():
    size = len(README.read_bytes())
    assert size <= README_LIMIT, f"README.md is {size} bytes; the limit is {README_LIMIT}"


def test_readme_two_commands_use_separate_environments():
    demo, tests = _readme_commands()
    venv = re.compile(r"python3 -m venv (\S+) && \. (\S+)/bin/activate")
    demo_env, tests_env = venv.match(demo).groups(), venv.match(tests).groups()
    assert demo_env[0] == demo_env[1] and tests_env[0] == tests_env[1]
    assert demo_env[0] != tests_env[0]
    assert demo.endswith("cvtlab demo") and tests.endswith("python -m pytest")


def test_ci_runs_exactly_the_readme_test_command():
    _, tests = _readme_commands()
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8")
    assert any(line.startswith(tests) for line in ci.splitlines()), (
        f".ci/run must run the README's test command:\n{tests}")
    for needed in ("scripts/ci_postgres.sh", "ruff check .", "mkdocs build --strict",
                   "pip wheel", "cvtlab demo", "CVTLAB_EXPECT_INSTALLED=1"):
        assert needed in ci, needed


# ---- what the pages say and link to ----------------------------------------------------------

TEAM_TEXT = re.compile(r"the brief|DESIGN\.md|\.\./shared|/work/|shared/(?:validation|seed)|"
                       r"2-core|this machine|the lead\b|seed/", re.IGNORECASE)


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_no_text_meant_for_the_team(page):
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        assert not TEAM_TEXT.search(line), f"{page_id(page)}:{number}: {line.strip()}"


def test_no_text_meant_for_the_team_in_what_ships():
    """Docstrings, examples and catalogues that ship name no folder of the team's, no brief
    and no machine (the thesis is cited as docs/thesis.md)."""
    package = REPO / "src" / "cvtlab"
    shipped = [p for p in package.rglob("*") if p.suffix in (".py", ".toml", ".md", ".csv")]
    assert len(shipped) > 50
    for path in shipped:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            assert not TEAM_TEXT.search(line), f"{path.relative_to(REPO)}:{number}: {line}"


LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_links_stay_inside_the_repository(page):
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        for target in LINK.findall(line):
            if re.match(r"[a-z]+://|mailto:", target):
                continue
            path = target.split("#")[0]
            if not path:
                continue
            resolved = (page.parent / path).resolve()
            assert resolved.is_relative_to(REPO), f"{page_id(page)}:{number}: {target}"
            assert resolved.exists(), f"{page_id(page)}:{number}: {target} does not exist"


def _headings(page: Path) -> list[str]:
    return [line.lstrip("#").strip() for line in page.read_text(encoding="utf-8").splitlines()
            if line.startswith("#")]


def test_docs_the_code_cites_exist():
    cited = set()
    for source in (REPO / "src" / "cvtlab").rglob("*.py"):
        text = " ".join(source.read_text(encoding="utf-8").split())
        for name in re.findall(r"docs/([a-z][a-z0-9_-]*\.md)", text):
            assert (DOCS / name).is_file(), f"{source.name} cites docs/{name}"
        for title in re.findall(r'docs/physics\.md, "([^"]+)"', text):
            cited.add(("physics.md", title))
        for case in re.findall(r"docs/validation\.md, case (\d+)", text):
            cited.add(("validation.md", f"Case {case}"))
        if "docs/validation.md (the Terps 2024 car)" in text or \
                "docs/validation.md, the Terps 2024 car" in text:
            cited.add(("validation.md", "The Terps 2024 car"))
    assert cited, "expected the code to cite docs sections"
    for page, title in sorted(cited):
        assert any(h == title or h.startswith(title + " ") for h in _headings(DOCS / page)), \
            f"docs/{page} has no section {title!r}"


def test_physics_sections_are_titled_as_the_code_cites_them():
    headings = _headings(DOCS / "physics.md")
    for title in ("Primary", "Secondary", "Belt closure", "Capacity", "Dynamics", "Losses",
                  "Fidelity ladder"):
        assert title in headings, title


# ---- generated blocks and the site build ---------------------------------------------------------

def _docs_tables():
    spec = importlib.util.spec_from_file_location("docs_tables",
                                                  REPO / "scripts" / "docs_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MARKER = re.compile(r"^<!-- cvtlab:([a-z0-9-]+) -->$", re.MULTILINE)


def test_generated_blocks_are_known_and_compute(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    tables = _docs_tables().TABLES
    used = {name for page in PAGES for name in MARKER.findall(page.read_text("utf-8"))}
    assert "setup-reference" in used
    assert used - {"setup-reference"} <= set(tables), used - set(tables)
    for name in sorted(used - {"setup-reference"}):
        text = tables[name]()
        assert text.strip(), name
        assert "nan" not in text.lower().split(), name


def test_setup_reference_page_is_generated_from_the_part_schemas():
    from cvtlab.io.reference import setup_reference_markdown

    page = (DOCS / "setup-file.md").read_text(encoding="utf-8")
    assert "<!-- cvtlab:setup-reference -->" in page
    pytest.importorskip("mkdocs")
    spec = importlib.util.spec_from_file_location("cvtlab_docs_hook",
                                                  DOCS / "hooks" / "cvtlab_docs.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    assert hook.generated("setup-reference") == setup_reference_markdown()


def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(site)], cwd=REPO, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    reference = (site / "setup-file" / "index.html").read_text(encoding="utf-8")
    assert "flyweight_mass" in reference and "helix_angle" in reference
    for html in site.rglob("*.html"):
        assert "<!-- cvtlab:" not in html.read_text(encoding="utf-8"), \
            f"a generated block was left unreplaced in {html.relative_to(site)}"
