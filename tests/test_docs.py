"""The documentation runs: its snippets, the command outputs it quotes, its links.

- Every ``>>>`` example in README.md and docs/*.md runs as a doctest (``tmp`` is a scratch folder;
  the working directory is the repository root).
- Every fenced ```python block runs as a script (unless the line before it is ``<!-- no-run -->``)
  in a scratch folder that holds ``build/AARWake.fmu`` built from a small table, and that table
  as ``table.npz``; it must exit 0 (the FMU embedding snippets of docs/fmu.md are such blocks).
- Every block after ``<!-- output-of: aarwake ARGS -->`` must be what ``aarwake ARGS`` prints now
  (run from the repository root). ``python tests/test_docs.py --update`` rewrites those blocks.
- Every relative link and image in them points at a file that exists.
"""

from __future__ import annotations

import contextlib
import doctest
import io
import os
import re
import shutil
import shlex
import subprocess
import textwrap
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
OUTPUT_OF = re.compile(r"<!-- output-of: (aarwake [^>]*?) -->\n```text\n(.*?)```", re.S)
RUN_BLOCK = re.compile(r"^([ ]*)```python\n(.*?)^[ ]*```", re.S | re.M)
#: an example that regenerates a table or compiles a native FMU: seconds of its own, so a slow test
BUILDS = re.compile(r"\bregenerate\(|\bbuild_native_\w*fmu\(")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)#\s]+)(?:#[^)]*)?\)")


def _ids(path):
    return str(path.relative_to(ROOT))


def _aarwake_output(args: str) -> str:
    """What ``aarwake ARGS`` prints to stdout, run in-process from the repository root."""
    from aarwake.cli import main

    buf = io.StringIO()
    here, columns = os.getcwd(), os.environ.get("COLUMNS")
    os.chdir(ROOT)  # contextlib.chdir is Python 3.11+, the project supports 3.10
    os.environ["COLUMNS"] = "100"  # argparse wraps help to the terminal's width
    try:
        with contextlib.redirect_stdout(buf):
            try:
                code = main(shlex.split(args)[1:])
            except SystemExit as exc:  # --help exits
                code = exc.code
    finally:
        os.chdir(here)
        if columns is None:
            os.environ.pop("COLUMNS")
        else:
            os.environ["COLUMNS"] = columns
    assert code == 0, f"'{args}' exited with {code}"
    return buf.getvalue()


def _doctest_params():
    """The documents with examples as test parameters; one whose examples regenerate or compile C: slow."""
    return [
        pytest.param(p, id=_ids(p), marks=[pytest.mark.slow] if BUILDS.search(p.read_text()) else [])
        for p in DOCS
        if ">>> " in p.read_text()
    ]


@pytest.mark.parametrize("path", _doctest_params())
def test_doctests(path, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = doctest.testfile(
        str(path),
        module_relative=False,
        globs={"tmp": tmp_path},
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
        verbose=False,
    )
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {path.name} failed (output above)"


def _output_blocks():
    return [(p, m.group(1), m.group(2)) for p in DOCS for m in OUTPUT_OF.finditer(p.read_text())]


@pytest.mark.parametrize(
    "path, args, quoted", _output_blocks(), ids=[f"{_ids(p)}: {a}" for p, a, _ in _output_blocks()]
)
def test_quoted_command_output_is_current(path, args, quoted):
    assert _aarwake_output(args) == quoted, (
        f"{path.name} quotes an old output of '{args}'; run 'python tests/test_docs.py --update'"
    )


def _run_blocks():
    blocks = []
    for p in DOCS:
        text = p.read_text()
        for k, m in enumerate(RUN_BLOCK.finditer(text)):
            if not text[: m.start()].rstrip().endswith("<!-- no-run -->"):
                blocks.append((p, k, textwrap.dedent(m.group(2))))
    return blocks


@pytest.fixture(scope="module")
def fmu_folder(tmp_path_factory, small_table):
    from aarwake.fmus.build import build_fmu

    folder = tmp_path_factory.mktemp("snippets")
    shutil.copyfile(small_table, folder / "table.npz")
    build_fmu(folder / "table.npz", folder / "build" / "AARWake.fmu")
    return folder


def _run_block_params():
    """The blocks as test parameters; a block that regenerates or builds a native FMU (compiles C): slow."""
    return [
        pytest.param(p, k, code, id=f"{p.name}-{k}", marks=[pytest.mark.slow] if BUILDS.search(code) else [])
        for p, k, code in _run_blocks()
    ]


@pytest.mark.parametrize("path, k, code", _run_block_params())
def test_run_blocks(path, k, code, fmu_folder):
    if "libcosimpy" in code:
        pytest.importorskip("libcosimpy")  # not installed on Python 3.10 (pyproject.toml)
    script = fmu_folder / f"snippet_{path.stem}_{k}.py"
    script.write_text(code)
    proc = subprocess.run([sys.executable, str(script)], cwd=fmu_folder, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"snippet {k} of {path.name} failed:\n{proc.stdout}\n{proc.stderr}"


@pytest.mark.parametrize("path", DOCS, ids=_ids)
def test_relative_links_resolve(path):
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)  # links inside code are not links
    missing = [
        target
        for target in LINK.findall(text)
        if not re.match(r"[a-z]+:", target) and not (path.parent / target).exists()
    ]
    assert not missing, f"{path.name} links to missing files: {missing}"


def test_docs_index_lists_every_subcommand_with_its_help():
    from aarwake.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    rows = dict(re.findall(r"^\| `aarwake ([\w-]+)` \| (.*?) \|$", (ROOT / "docs" / "README.md").read_text(), re.M))
    helps = {action.dest: action.help for action in sub._choices_actions}
    assert rows == helps


def test_docs_index_lists_every_doc():
    index = (ROOT / "docs" / "README.md").read_text()
    for doc in sorted((ROOT / "docs").glob("*.md")):
        if doc.name != "README.md":
            assert f"({doc.name})" in index, f"docs/README.md does not link {doc.name}"


def update():
    """Rewrite every output-of block with what the command prints now."""
    for path in DOCS:
        text = path.read_text()
        new = OUTPUT_OF.sub(
            lambda m: f"<!-- output-of: {m.group(1)} -->\n```text\n{_aarwake_output(m.group(1))}```", text
        )
        if new != text:
            path.write_text(new)
            print(f"updated {path.relative_to(ROOT)}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--update"]:
        update()
    else:
        sys.exit("usage: python tests/test_docs.py --update   (rewrites the quoted command outputs)")


FIGURES_FROM = re.compile(r"<!-- figures-from: (\S+) -->\n(.*?)<!-- end -->", re.S)
NUMBER = re.compile(r"(?<![\w.])\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?")


def _figure_blocks():
    return [(p, m.group(1), m.group(2)) for p in DOCS for m in FIGURES_FROM.finditer(p.read_text())]


def _table_rows(text):
    """(cells, is_header) for every Markdown table row of ``text``."""
    lines = text.splitlines()
    rows = []
    for k, line in enumerate(lines):
        if line.startswith("|") and not re.fullmatch(r"\|[\s|:-]*", line):
            header = k + 1 < len(lines) and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[k + 1]) is not None
            rows.append(([c.strip() for c in line.strip().strip("|").split("|")], header))
    return rows


def _is_subsequence(part, whole):
    it = iter(whole)
    return all(any(x == y for y in it) for x in part)


def copied_figures_problems(block: str, source_text: str) -> list[str]:
    """What is wrong with a block that quotes ``source_text``: each quoted table row must name a row
    of the source by its first cell, and its numbers must be that row's, in the same order."""
    problems = []
    source = {}
    for cells, header in _table_rows(source_text):
        if not header:
            source.setdefault(cells[0], []).append(NUMBER.findall(" | ".join(cells[1:])))
    rows = _table_rows(block)
    outside = re.sub(r"^\|.*$", "", block, flags=re.M)
    if NUMBER.search(outside):
        problems.append(f"figures outside a table row: {NUMBER.findall(outside)}")
    if not [c for c, header in rows if not header]:
        problems.append("no quoted rows")
    for cells, header in rows:
        numbers = NUMBER.findall(" | ".join(cells[1:]))
        if header:
            continue  # column names (a criterion such as "over 0.001"), not figures
        if cells[0] not in source:
            problems.append(f"no row '{cells[0]}' in the source")
        elif not numbers:
            problems.append(f"row '{cells[0]}' quotes no figure")
        elif not any(_is_subsequence(numbers, theirs) for theirs in source[cells[0]]):
            problems.append(f"row '{cells[0]}' quotes {numbers}, the source's row has {source[cells[0]]}")
    return problems


@pytest.mark.parametrize(
    "path, source, block", _figure_blocks(), ids=[f"{_ids(p)} <- {s}" for p, s, _ in _figure_blocks()]
)
def test_copied_figures_are_the_sources_row_for_row(path, source, block):
    """A doc that copies figures (the README's summaries, the guides' speeds from figures.md) copies
    them as table rows, each the same row of the source: a stale or misplaced number fails."""
    problems = copied_figures_problems(block, (path.parent / source).read_text())
    assert not problems, f"{_ids(path)} quotes {source} wrongly: " + "; ".join(problems)


def test_the_copied_figures_check_can_fail():
    source = "| figure | value | unit |\n| --- | --- | --- |\n| cycle | 41.6 | us |\n| init | 0.116 | s |\n"
    assert copied_figures_problems("| figure | value |\n| --- | --- |\n| cycle | 41.6 us |\n", source) == []
    assert copied_figures_problems("| cycle | 0.116 us |\n", source)  # a number of another row
    assert copied_figures_problems("| cycle | 41.7 us |\n", source)  # a stale number
    assert copied_figures_problems("| speed | 41.6 us |\n", source)  # a row the source does not have
    assert copied_figures_problems("the cycle takes 41.6 us\n", source)  # prose, not a row


def _figures_module():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import figures
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return figures


def test_a_benchmark_replaces_its_own_figures_and_keeps_the_others(tmp_path):
    import datetime

    figures = _figures_module()
    path = tmp_path / "figures.json"
    when = datetime.datetime(2026, 12, 20, 10, 30, tzinfo=datetime.timezone.utc)
    figures.record("bench_fmu.py", [("AARWake cycle, median", 41.6, "us"), ("ratio", 4.6, "")], 1.0, path, when)
    figures.record("bench_kernel.py", [("kernel", 0.8, "G pairs/s")], 0.5, path, when)
    figures.record("bench_fmu.py", [("AARWake cycle, median", 40.1, "us")], 0.2, path, when)
    rows = {r["figure"]: r for r in figures.read_record(path)}
    assert (rows["AARWake cycle, median"]["value"], rows["AARWake cycle, median"]["load"]) == (40.1, 0.2)
    assert rows["ratio"]["value"] == 4.6 and rows["kernel"]["date"] == "2026-12-20 10:30 UTC"
    with pytest.raises(ValueError, match="twice"):
        figures.record("bench_kernel.py", [("ratio", 1.0, "")], None, path, when)
    with pytest.raises(ValueError, match="unknown benchmark"):
        figures.record("bench_nothing.py", [("x", 1.0, "")], None, path, when)


def test_the_figures_page_is_the_record():
    figures = _figures_module()
    rows = figures.read_record()
    names = [r["figure"] for r in rows]
    assert len(names) == len(set(names)), "a figure name appears twice in benchmarks/figures.json"
    assert {r["benchmark"] for r in rows} <= set(figures.BENCHMARKS)
    assert all(set(r) == {"benchmark", "figure", "value", "unit", "date", "load", "machine"} for r in rows)
    assert (ROOT / "docs" / "figures.md").read_text() == figures.render(rows), (
        "docs/figures.md is not benchmarks/figures.json: run 'python benchmarks/figures.py'"
    )


def test_every_meta_key_of_the_shipped_table_is_documented():
    from aarwake.shipped import default_table_path
    from aarwake.runtime.table import read_table_meta

    if not default_table_path().is_file():
        pytest.skip("the shipped table is not there (aarwake regenerate makes it)")
    text = (ROOT / "docs" / "table_format.md").read_text()
    undocumented = sorted(k for k in read_table_meta(default_table_path()) if f"`{k}`" not in text)
    assert not undocumented, f"docs/table_format.md does not describe the meta key(s) {undocumented}"


def test_the_guides_positions_table_is_the_refuelling_data():
    """docs/fmu.md's table of contact and pre-contact positions is aarwake/refuelling.py's, with the
    single point's verdict there (the shipped table's rule)."""
    from aarwake.refuelling import positions, trust_at_positions
    from aarwake.shipped import default_table_path

    text = (ROOT / "docs" / "fmu.md").read_text()
    start = text.index("| receiver, station | contact x, y, z |")
    quoted = {}
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        quoted[cells[0]] = cells[1:]
    where = {(r, s, what): xyz for r, s, what, xyz in positions() if r != "-"}
    expected = {
        f"{r}, {s}": [", ".join(f"{v:.2f}" for v in where[(r, s, w)]) for w in ("contact", "pre-contact")]
        for r, s, w in where
    }
    assert {k: v[:2] for k, v in quoted.items()} == expected
    if default_table_path().is_file():
        verdicts = {}
        for receiver, station, _, verdict in trust_at_positions():
            verdicts.setdefault(f"{receiver}, {station}", set()).add(verdict == "trusted")
        for key, cells in quoted.items():
            assert verdicts[key] == {cells[2] == "trusted"}, (key, cells[2])


#: how a command in the docs must start: the README's set-up leaves the tools in .venv/bin, and a
#: bare ``python`` or ``aarwake`` may be another interpreter, without numba or the package
BARE_COMMAND = re.compile(r"^\s*(?:\$ )?(python3?|pip3?|pytest|aarwake|ruff)\b(?!-)")
SHELL_LANGUAGES = {"", "sh", "bash", "console", "shell"}


def _shell_blocks(text: str) -> list[str]:
    """The contents of the fenced blocks of ``text`` that hold shell commands (no language, or sh)."""
    blocks, language, lines = [], None, []
    for line in text.splitlines():
        fence = re.match(r"\s*```(\S*)", line)
        if fence and language is None:
            language, lines = fence.group(1), []
        elif fence:
            if language in SHELL_LANGUAGES:
                blocks.append("\n".join(lines))
            language = None
        elif language is not None:
            lines.append(line)
    return blocks


def bare_commands(text: str) -> list[str]:
    """The command lines of ``text``'s shell blocks that call a tool without its .venv/bin path
    (``python3 -m venv``, which makes the environment, is the one exception)."""
    found = []
    for block in _shell_blocks(text):
        for line in block.splitlines():
            for command in re.split(r"&&|;|\|", line.split("#")[0]):
                if BARE_COMMAND.match(command) and not re.match(r"\s*python3 -m venv\b", command):
                    found.append(command.strip())
    return found


INLINE_COMMAND = re.compile(r"(?<!`)`((?:python3?|pip3?|pytest) [^`]*)`")


def bare_inline_commands(text: str) -> list[str]:
    """Inline code spans outside fenced blocks that are a python, pip or pytest command without .venv/bin/."""
    prose = re.sub(r"^\s*```.*?^\s*```", "", text, flags=re.S | re.M)
    return [c for c in INLINE_COMMAND.findall(prose) if not c.startswith("python3 -m venv")]


def test_bare_commands_are_found():
    assert bare_inline_commands("run `python benchmarks/x.py` or `.venv/bin/python y.py`, `python3 -m venv`") == [
        "python benchmarks/x.py"
    ]
    assert bare_commands("```\npython build_fmu.py\naarwake info x  # a comment\n```\n") == [
        "python build_fmu.py",
        "aarwake info x",
    ]
    assert bare_commands("```sh\npython3 -m venv .venv && .venv/bin/aarwake demo\n```\n") == []
    assert bare_commands("```text\naarwake regenerate: done\n```\n") == []  # output, not a command


@pytest.mark.parametrize("path", DOCS, ids=_ids)
def test_the_docs_commands_work_after_the_readmes_set_up(path):
    """Every command a doc shows runs as written after the README's set-up: tools from .venv/bin."""
    bare = bare_commands(path.read_text()) + bare_inline_commands(path.read_text())
    assert not bare, f"{_ids(path)} shows commands without .venv/bin/ (write .venv/bin/...): {bare}"
