"""The README and docs/ say only what the code does: every quoted command parses, every relative
link resolves, the README stays short with a contents list that matches its headings, and the
example reality and randomisation files load through the toolkit's own loaders."""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib.util
import io
import re
import shlex
import tomllib
from dataclasses import fields
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = [README, *sorted((ROOT / "docs").glob("*.md"))]
RUN = "python experiments/run.py"
BENCH = "python experiments/bench.py"
MAX_README_LINES = 200

FENCE = re.compile(r"^(```|~~~)")
LINK = re.compile(r"(?<!!)\[([^\]]*)\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


# -- reading markdown ---------------------------------------------------------------------------


def split_markdown(text: str) -> tuple[list[tuple[str, list[str]]], list[str]]:
    """``(fenced blocks as (info string, lines), prose lines)``; prose lines of a block are blank."""
    blocks: list[tuple[str, list[str]]] = []
    prose: list[str] = []
    current: list[str] | None = None
    for line in text.splitlines():
        if FENCE.match(line.strip()):
            if current is None:
                current = []
                blocks.append((line.strip().lstrip("`~").strip(), current))
            else:
                current = None
            prose.append("")
        elif current is not None:
            current.append(line)
            prose.append("")
        else:
            prose.append(line)
    return blocks, prose


def shell_commands(lines: list[str]) -> list[str]:
    """The simple commands of shell lines: continuations joined, comments dropped, split at
    ``&&``, ``||`` and ``;``. A line that is not valid shell is kept whole (to be reported)."""
    joined, pending = [], ""
    for line in lines:
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        joined.append(pending + line)
        pending = ""
    if pending:
        joined.append(pending)
    commands = []
    for line in joined:
        try:
            words = shlex.split(line, comments=True)
        except ValueError:
            commands.append(line.strip())
            continue
        current: list[str] = []
        for word in [*words, "&&"]:
            if word in ("&&", "||", ";"):
                if current:
                    commands.append(shlex.join(current))
                current = []
            else:
                current.append(word)
    return commands


def quoted_commands(path: Path, prefix: str) -> list[str]:
    """Every command starting with ``prefix`` in ``path``: in code blocks and in inline code."""
    blocks, prose = split_markdown(path.read_text())
    found = [cmd for _, lines in blocks for cmd in shell_commands(lines) if cmd.startswith(prefix)]
    # inline code may wrap across a line break; collapse whitespace inside it
    for span in re.findall(r"`([^`]+)`", "\n".join(prose)):
        span = " ".join(span.split())
        if span.startswith(prefix):
            found.extend(cmd for cmd in shell_commands([span]) if cmd.startswith(prefix))
    return found


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading (markup and punctuation dropped, spaces to hyphens)."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link keeps its text
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def headings(path: Path) -> list[tuple[int, str]]:
    _, prose = split_markdown(path.read_text())
    return [(len(m.group(1)), m.group(2)) for line in prose if (m := HEADING.match(line))]


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for _, text in headings(path):
        slug = github_slug(text)
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return out


# -- the two command-line parsers ---------------------------------------------------------------


def load_module(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@functools.cache
def run_parser() -> argparse.ArgumentParser:
    return load_module("run_for_docs", ROOT / "experiments" / "run.py").make_parser()


class _CapturedParser(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        self.parser = parser


@functools.cache
def bench_parser() -> argparse.ArgumentParser:
    """bench.py's own parser: its ``make_parser`` if it has one, else the parser its ``main``
    builds, taken at its ``parse_args`` call (so no benchmark runs)."""
    module = load_module("bench_for_docs", ROOT / "experiments" / "bench.py")
    if hasattr(module, "make_parser"):
        return module.make_parser()

    def capture(self, *args, **kwargs):
        raise _CapturedParser(self)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(argparse.ArgumentParser, "parse_args", capture)
        try:
            module.main()
        except _CapturedParser as caught:
            return caught.parser
    raise AssertionError("experiments/bench.py's main() returned without parsing its arguments")


def run_argv(argv: list[str]) -> list[str]:
    """The arguments as run.py's ``main`` hands them to its parser: no command (or an option first)
    is the main job, and ``--debug`` is taken out wherever it is."""
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["main", *argv]
    return [a for a in argv if a != "--debug"]


def parse_error(command: str) -> str | None:
    """None when ``command`` (a run.py or bench.py command line) parses, else why it does not."""
    try:
        words = shlex.split(command, comments=True)
    except ValueError as exc:
        return f"{command!r}: not a shell command ({exc})"
    if words[:2] == ["python", "experiments/run.py"]:
        parser, argv = run_parser(), run_argv(words[2:])
    elif words[:2] == ["python", "experiments/bench.py"]:
        parser, argv = bench_parser(), words[2:]
    else:
        return f"{command!r}: neither run.py nor bench.py"
    stderr, stdout = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(stdout):
            parser.parse_args(argv)
    except SystemExit as exc:
        if exc.code == 0 and ("-h" in argv or "--help" in argv):
            return None  # --help prints and exits 0
        lines = [line for line in stderr.getvalue().splitlines() if line.strip()]
        return f"{command!r}: {lines[-1] if lines else f'exit {exc.code}'}"  # argparse's error line
    return None


# -- commands -----------------------------------------------------------------------------------


def test_every_doc_page_is_checked():
    names = {p.name for p in DOCS}
    assert {"README.md", "mdp-and-schemes.md", "learners-and-training.md", "your-own-network.md", "results.md", "speed.md", "bad-input.md"} <= names


def test_the_command_checker_can_fail():
    assert parse_error(f"{RUN} train --scheme s2r2l --episodes 2") is None
    assert parse_error(f"{RUN}") is None  # the main job
    assert parse_error(f"{RUN} --seed 3") is None  # the main job's option
    assert parse_error(f"{RUN} evaluate --help") is None
    assert parse_error(f"{BENCH} --skip memory cluster --seconds 600") is None
    assert "--episodes" in parse_error(f"{RUN} train --episodes many")
    assert "invalid choice" in parse_error(f"{RUN} frobnicate")
    assert "unrecognized arguments" in parse_error(f"{RUN} evaluate --no-such-option")
    assert "invalid choice" in parse_error(f"{RUN} reproduce {{calibration,testing}} --scale reduced")
    assert "invalid choice" in parse_error(f"{BENCH} --skip everything")
    assert "unrecognized arguments" in parse_error(f"{BENCH} --no-such-option")


def test_the_extractor_finds_commands_in_blocks_inline_and_chains(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "```bash\npip install -e . && python experiments/run.py train \\\n    --episodes 2   # a comment\n```\n"
        "Run `python experiments/bench.py\n--seconds 60` or `python experiments/run.py evaluate`.\n"
    )
    assert quoted_commands(page, RUN) == ["python experiments/run.py train --episodes 2", "python experiments/run.py evaluate"]
    assert quoted_commands(page, BENCH) == ["python experiments/bench.py --seconds 60"]


def test_the_readme_quotes_the_main_commands():
    run = quoted_commands(README, RUN)
    for command in ("train", "evaluate", "compare", "reproduce"):
        assert any(shlex.split(c, comments=True)[2:3] == [command] for c in run), command
    assert RUN in run and quoted_commands(README, BENCH)


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_quoted_command_parses(path):
    commands = quoted_commands(path, RUN) + quoted_commands(path, BENCH)
    errors = [error for command in commands if (error := parse_error(command))]
    assert errors == [], f"{path.relative_to(ROOT)}: commands that do not parse:\n" + "\n".join(errors)


# -- links and the README's shape -----------------------------------------------------------------


def relative_links(path: Path) -> list[str]:
    _, prose = split_markdown(path.read_text())
    text = re.sub(r"`[^`]*`", "", "\n".join(prose))  # a link inside inline code is code
    return [target for _, target in LINK.findall(text) if not re.match(r"^[a-z][a-z0-9+.-]*:", target)]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_resolves(path):
    broken = []
    for target in relative_links(path):
        file, _, fragment = target.partition("#")
        resolved = (path.parent / file).resolve() if file else path
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif fragment and resolved.suffix == ".md" and fragment not in anchors(resolved):
            broken.append(f"{target}: no heading '#{fragment}' in {resolved.relative_to(ROOT)}")
    assert broken == [], f"{path.relative_to(ROOT)}:\n" + "\n".join(broken)


def test_the_link_checker_can_fail(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# Title\n\n## A section\n\n[ok](#a-section) [bad](missing.md) [web](https://example.org) `[code](x.md)`\n")
    assert relative_links(page) == ["#a-section", "missing.md"]
    assert anchors(page) == {"title", "a-section"}


def test_github_slugs():
    assert github_slug('Fine-tuning for "real"') == "fine-tuning-for-real"
    assert github_slug("Test networks from SUMO's tools") == "test-networks-from-sumos-tools"
    assert github_slug("Schemes: IDQL, S2RL, S2R2L") == "schemes-idql-s2rl-s2r2l"
    assert github_slug("What a training run writes, TensorBoard") == "what-a-training-run-writes-tensorboard"


def test_the_readme_is_short():
    lines = README.read_text().splitlines()
    assert len(lines) < MAX_README_LINES, f"README.md has {len(lines)} lines; move detail into docs/"


def test_the_readme_opens_with_the_two_fresh_machine_commands():
    blocks, _ = split_markdown(README.read_text())
    info, lines = blocks[0]
    assert info == "bash"
    commands = [line for line in lines if line.strip()]
    assert commands[0].endswith("&& python experiments/run.py")  # .ci/run runs the second line
    assert commands[1].endswith("&& python -m pytest -q")


def test_the_readme_contents_match_its_headings():
    text = README.read_text()
    _, prose = split_markdown(text)
    sections = [title for level, title in headings(README) if level == 2]
    assert sections and sections[0] == "Contents", "the README's first section is its contents list"
    start = prose.index("## Contents")
    entries = []
    for line in prose[start + 1 :]:
        if line.startswith("#"):
            break
        if m := re.match(r"^\s*[-*]\s+\[([^\]]+)\]\(#([^)]+)\)\s*$", line):
            entries.append((m.group(1), m.group(2)))
        elif line.strip():
            raise AssertionError(f"not a contents entry: {line!r}")
    assert [title for title, _ in entries] == sections[1:], "the contents list and the README's sections differ"
    assert [anchor for _, anchor in entries] == [github_slug(title) for title in sections[1:]]
    assert start < 30, "the contents list should sit near the top"


# -- the example settings files -------------------------------------------------------------------


def toml_examples(name: str) -> list[str]:
    """The TOML blocks of docs/your-own-network.md that open with the comment ``# <name>``."""
    blocks, _ = split_markdown((ROOT / "docs" / "your-own-network.md").read_text())
    return ["\n".join(lines) for info, lines in blocks if info == "toml" and lines and lines[0].startswith(f"# {name}")]


def settings_file(text: str, table: str) -> dict:
    """As ``run.py --reality/--randomise`` reads a file: its ``[table]``, or the whole file."""
    data = tomllib.loads(text)
    return data.get(table, data)


def test_the_example_reality_file_loads_and_names_every_setting():
    from sb3_tsc.scenario import RealityConfig, ScenarioConfig

    (example,) = toml_examples("reality.toml")
    reality = RealityConfig.from_dict(settings_file(example, "reality"))
    assert not reality.is_identity and reality.changes_drivers and reality.changes_od_weights and reality.changes_sensing
    reality.check_for_files()  # as shown, it also applies to your own route files
    ScenarioConfig(demand="test", reality=settings_file(example, "reality"))  # and to the built-in grid
    named = set(re.findall(r"^#?\s*([a-z0-9_]+)\s*=", example, flags=re.M))
    missing = {f.name for f in fields(RealityConfig)} - named
    assert not missing, f"the example reality file leaves out {sorted(missing)}"
    # a key shown commented out must be valid once uncommented (on the grid)
    uncommented = re.sub(r"^#\s*([a-z0-9_]+\s*=)", r"\1", example, flags=re.M)
    ScenarioConfig(demand="test", reality=settings_file(uncommented, "reality"))


def test_the_example_ranges_file_loads():
    from sb3_tsc.scenario import ScenarioConfig
    from sb3_tsc.scenario.randomisation import RealityRanges

    (example,) = toml_examples("ranges.toml")
    ranges = RealityRanges.from_dict(settings_file(example, "randomise"))
    assert ranges.ranges and ranges.draw(0) != ranges.draw(1)
    ScenarioConfig(demand="train", randomise=settings_file(example, "randomise"))


def test_the_reality_loader_refuses_what_the_example_must_not_hold():
    from sb3_tsc.errors import ConfigError
    from sb3_tsc.scenario import RealityConfig

    with pytest.raises(ConfigError):
        RealityConfig.from_dict({"sigmaa": 0.5})
    with pytest.raises(ConfigError):
        RealityConfig.from_dict({"sigma": 2.0})
