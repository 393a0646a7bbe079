"""Every snippet in the README runs: Python blocks are executed, command lines are parsed by the CLI
(and the cheap ones run), and the set-up commands are the ones CI uses."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from crawler_gym.cli import _build_parser

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, flags=re.DOTALL)


def _commands(blocks: list[tuple[str, str]] = BLOCKS) -> list[list[str]]:
    out = []
    for lang, body in blocks:
        if lang != "bash":
            continue
        for line in body.replace("\\\n", " ").strip().splitlines():
            for part in line.split("&&"):
                out.append(shlex.split(part.strip(), comments=True))
    return out


@pytest.mark.parametrize("index", [i for i, (lang, _) in enumerate(BLOCKS) if lang == "python"])
def test_python_snippet_runs(index, capsys):
    """Each snippet runs, and prints what its ``# prints: ...`` comments say."""
    exec(compile(BLOCKS[index][1], f"README block {index}", "exec"), {})  # noqa: S102 - running the snippet is the test
    expected = re.findall(r"# prints: (.*)", BLOCKS[index][1])
    if expected:
        assert capsys.readouterr().out.splitlines() == expected


@pytest.mark.slow  # one rendered episode (~500 steps at a small frame size)
def test_the_demo_command_climbs_its_step(tmp_path, capsys):
    from crawler_gym.cli import main

    demo = next(c for c in _commands() if c[:2] == ["crawler-gym", "demo"])
    out = demo.index("--out")
    assert main([*demo[1:out], "--out", str(tmp_path / "step.gif"), "--size", "64x48", "--every", "10"]) == 0
    assert "goal" in capsys.readouterr().out


def test_every_crawler_gym_command_parses():
    commands = [c for c in _commands() if c and c[0] == "crawler-gym"]
    assert len(commands) >= 5
    parser = _build_parser()
    for command in commands:
        parser.parse_args(command[1:])  # argparse exits (a test failure) on a bad command


def test_set_up_commands_are_what_ci_runs():
    ci = (REPO / ".ci" / "run").read_text()
    installs = {" ".join(c) for c in _commands() if c[:2] == ["pip", "install"]}
    assert installs == {"pip install torch==2.13.0", "pip install -e .[all]"}
    assert "pip install torch==2.13.0" in ci and 'pip install -e ".[all]"' in ci
    tests = [c for c in _commands() if c[:3] == ["python", "-m", "pytest"]]
    assert tests and " ".join(tests[0]) in ci


def test_readme_pictures_exist():
    for path in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README):
        assert (REPO / path).is_file(), path


MAX_README_LINES = 150
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
GUIDES = sorted((REPO / "docs").glob("*.md"))


def _between(text: str, start: str, end: str) -> str:
    assert text.count(start) == 1 and text.count(end) == 1, f"one {start} and one {end} needed"
    return text.split(start, 1)[1].split(end, 1)[0].strip("\n")


def test_the_readme_is_a_short_front_door():
    lines = README.splitlines()
    assert len(lines) <= MAX_README_LINES, f"README.md has {len(lines)} lines; at most {MAX_README_LINES}"
    # a typed test count goes stale with the next test: the test command says how many there are
    assert not re.search(r"\b\d[\d,]* tests?\b", README), "README.md types a test count"


def test_the_readme_env_table_is_generated_from_the_code():
    from crawler_gym.envs.spec_doc import env_table_markdown

    table = _between(README, "<!-- envs:start -->", "<!-- envs:end -->")
    assert table == env_table_markdown(), "README's env table is stale: paste env_table_markdown() between its markers"
    import crawler_gym

    assert [row.split(" | ")[0].strip("| `") for row in table.splitlines()[2:]] == list(crawler_gym.ENV_IDS)


GUIDE_SNIPPETS = [
    (page, body)
    for page in GUIDES
    for lang, body in re.findall(r"```(\w+)\n(.*?)```", page.read_text(), flags=re.DOTALL)
    if lang == "python"
]


@pytest.mark.parametrize("page, body", GUIDE_SNIPPETS, ids=[f"{p.name}-{i}" for i, (p, _) in enumerate(GUIDE_SNIPPETS)])
def test_python_snippets_in_the_guides_run(page: Path, body: str):
    exec(compile(body, str(page.relative_to(REPO)), "exec"), {})  # noqa: S102 - running the snippet is the test


@pytest.mark.parametrize("page", [*GUIDES, REPO / "baselines" / "README.md"], ids=lambda p: str(p.relative_to(REPO)))
def test_the_guides_crawler_gym_commands_parse(page: Path):
    parser = _build_parser()
    for command in _commands(re.findall(r"```(\w+)\n(.*?)```", page.read_text(), flags=re.DOTALL)):
        if command and command[0] == "crawler-gym":
            parser.parse_args(command[1:])  # argparse exits (a test failure) on a bad command


def test_the_envs_guide_embeds_the_generated_tables():
    from crawler_gym.envs.spec_doc import env_table_markdown, shared_spec_markdown

    guide = (REPO / "docs" / "envs.md").read_text()
    assert _between(guide, "<!-- envs:start -->", "<!-- envs:end -->") == env_table_markdown(), (
        "docs/envs.md's env table is stale: paste env_table_markdown() between its markers"
    )
    spec = _between(guide, "<!-- spec:start -->", "<!-- spec:end -->")
    assert spec == shared_spec_markdown(), "docs/envs.md's spec is stale: paste shared_spec_markdown() between markers"
    for heading in ("Action space", "Observation space", "Reward", "Episode end", "Info (reset and step)"):
        assert f"## {heading}" in spec


def test_the_readme_headline_is_what_the_committed_results_give():
    from evaluate.board.render import README_END, README_START, readme_section, update_between_markers

    _between(README, README_START, README_END)  # fails on missing or doubled markers
    fresh = update_between_markers(README, README_START, README_END, readme_section(REPO / "evaluate" / "results"))
    assert README == fresh, "README's leaderboard block is stale: run `python -m evaluate.board`"


def test_update_between_markers_keeps_the_rest_and_refuses_missing_markers():
    from evaluate.board.render import update_between_markers

    text = "# x\n<!-- a -->\nold\n<!-- b -->\nafter\n"
    updated = update_between_markers(text, "<!-- a -->", "<!-- b -->", "new")
    assert updated == "# x\n<!-- a -->\nnew\n<!-- b -->\nafter\n"
    for broken in ("# x\nold\n<!-- b -->\n", "<!-- b -->\n<!-- a -->\n", "<!-- a -->\n<!-- a -->\n<!-- b -->\n"):
        with pytest.raises(ValueError, match="expected one '<!-- a -->'"):
            update_between_markers(broken, "<!-- a -->", "<!-- b -->", "new")


PAGES = [REPO / "README.md", REPO / "baselines" / "README.md", *GUIDES]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves(page: Path):
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.DOTALL)  # code blocks hold commands, not links
    broken = []
    for target in LINK.findall(text):
        path = target.split("#", 1)[0]
        if not path or re.match(r"[a-z]+:", path):  # an anchor on the page, or a URL
            continue
        if not (page.parent / path).exists():
            broken.append(target)
    assert not broken, f"{page.relative_to(REPO)} links to missing files: {broken}"


@pytest.mark.slow  # renders the whole board from the committed results (~30 s on 2 busy cores)
def test_leaderboard_check_fails_on_a_stale_readme_block(tmp_path: Path, capsys, monkeypatch):
    from evaluate.board.cli import main

    stale = tmp_path / "README.md"
    block = r"(<!-- leaderboard:start -->\n).*?(\n<!-- leaderboard:end -->)"
    stale.write_text(re.sub(block, r"\1old\2", README, flags=re.DOTALL))
    monkeypatch.chdir(REPO)  # the board's defaults: evaluate/results and evaluate/LEADERBOARD.md
    assert main(["--check", "--readme", str(stale)]) == 1
    err = capsys.readouterr().err
    assert f"{stale} is out of date: run `python -m evaluate.board`" in err
    assert "LEADERBOARD.md is out of date" not in err  # only the README block is stale
