"""The docs resolve: no reference to the contract the project was built from (it is not in the
repository), no dangling relative link or anchor in any Markdown file, and every docs/ path a
Python or TOML file names exists (with its anchor)."""

import re
from pathlib import Path

import pytest

from tests.conftest import ROOT
from tests.docs.markdown import anchors, github_anchor, links, repo_markdown

SKIP_DIRS = {".git", ".venv", "venv", "node_modules", "__pycache__", ".pytest_cache", ".ruff_cache", "build", "dist"}
CONTRACT_REF = "SPEC " + "\u00a7"  # spelt in pieces so this file does not match itself
TEXT_SUFFIXES = {".py", ".md", ".toml", ".json5", ".js", ".html", ".txt", ".cfg", ".yml", ".yaml"}
DOC_PATH = re.compile(r"(?<![\w/.-])(docs/[\w./-]+?\.md)(#[\w-]+)?")


def _files(suffixes) -> list[Path]:
    out = []
    for path in ROOT.rglob("*"):
        rel = path.relative_to(ROOT).parts
        if SKIP_DIRS & set(rel) or any(p.endswith(".egg-info") for p in rel):
            continue
        if path.is_file() and path.suffix in suffixes:
            out.append(path)
    return sorted(out)


def _anchor_ok(target: Path, anchor: str) -> bool:
    return anchor in anchors(target.read_text(encoding="utf-8"))


def test_github_anchor_rules():
    assert github_anchor("[[vehicle]]") == "vehicle"
    assert github_anchor("`[safety]`") == "safety"
    assert github_anchor("What a receiver in this stack drops, and counts") == (
        "what-a-receiver-in-this-stack-drops-and-counts"
    )
    assert github_anchor("State message (schema 1)") == "state-message-schema-1"
    assert github_anchor("The agent's side") == "the-agents-side"
    assert github_anchor("Setpoints (SET_ATTITUDE_TARGET)") == "setpoints-set_attitude_target"
    assert github_anchor("JSBSim aircraft (`sim_bridge/`)") == "jsbsim-aircraft-sim_bridge"
    assert anchors("# A\n## A\n```\n# not a heading\n```\n") == {"a", "a-1"}


def test_nothing_refers_to_the_contract_by_section():
    hits = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
        for path in _files(TEXT_SUFFIXES)
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
        if CONTRACT_REF in line
    ]
    assert not hits, "link to docs/ instead (python3 /work/spec_refs.py rewrites them):\n" + "\n".join(hits)


@pytest.mark.parametrize("md", repo_markdown(ROOT), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_in_markdown_resolves(md: Path):
    text = md.read_text(encoding="utf-8")
    bad = []
    for href in links(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", href):  # https:, mailto: ...
            continue
        file, _, anchor = href.partition("#")
        target = md if not file else (md.parent / file).resolve()
        if not target.exists():
            bad.append(f"{href}: no such file")
        elif anchor and target.suffix == ".md" and not _anchor_ok(target, anchor):
            bad.append(f"{href}: no heading with anchor #{anchor} in {target.relative_to(ROOT)}")
    assert not bad, f"{md.relative_to(ROOT)}:\n" + "\n".join(bad)


def test_every_docs_path_named_in_code_exists():
    bad = []
    for path in _files({".py", ".toml"}):
        if path.is_relative_to(ROOT / "tests" / "docs"):
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for file, anchor in DOC_PATH.findall(line):
                target = ROOT / file
                if not target.is_file():
                    bad.append(f"{path.relative_to(ROOT)}:{n}: {file} does not exist")
                elif anchor and not _anchor_ok(target, anchor[1:]):
                    bad.append(f"{path.relative_to(ROOT)}:{n}: {file} has no heading {anchor}")
    assert not bad, "\n".join(bad)


def test_the_readme_is_short_and_keeps_the_ci_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 200
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    ci_tests = ci.split("pip install", 1)[1]
    assert any(line.endswith(ci_tests) for line in readme.splitlines()), "README's test command is not .ci/run's"
    assert "docs/img/circumnavigation.png" in readme.split("\n## ", 1)[0]
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
