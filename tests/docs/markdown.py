"""Just enough Markdown for the docs tests: sections, table rows, links and GitHub's anchors."""

import re
import unicodedata
from pathlib import Path

_FENCE = re.compile(r"^(```|~~~)")


def strip_code_blocks(text: str) -> str:
    """The text with fenced code blocks blanked (their lines kept, so line numbers hold)."""
    out, inside = [], False
    for line in text.splitlines():
        if _FENCE.match(line.strip()):
            inside = not inside
            out.append("")
            continue
        out.append("" if inside else line)
    return "\n".join(out)


def headings(text: str) -> list[tuple[int, str]]:
    """(level, title) of every ATX heading outside code blocks."""
    found = []
    for line in strip_code_blocks(text).splitlines():
        m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
        if m:
            found.append((len(m.group(1)), m.group(2)))
    return found


def github_anchor(title: str) -> str:
    """The id GitHub gives a heading: lower case, markup and punctuation dropped, spaces to '-'."""
    title = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", title)  # a link keeps its text
    title = re.sub(r"<[^>]+>", "", title)
    title = title.lower()
    kept = []
    for ch in title:
        cat = unicodedata.category(ch)
        if ch in " -_" or cat[0] in "LN":
            kept.append(ch)
        # everything else (punctuation, symbols, backticks) is dropped
    return "".join(kept).replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every heading anchor of a document, with GitHub's -1, -2 suffixes for repeats."""
    seen: dict[str, int] = {}
    out = set()
    for _level, title in headings(text):
        base = github_anchor(title)
        n = seen.get(base, 0)
        out.add(base if n == 0 else f"{base}-{n}")
        seen[base] = n + 1
    return out


def sections(text: str, level: int = 2) -> dict[str, str]:
    """Heading title -> its body, for headings of ``level`` (the body runs to the next one)."""
    body: dict[str, list[str]] = {}
    current = None
    for line in strip_code_blocks(text).splitlines():
        m = re.match(r"^(#{1,6})\s+(.*?)\s*$", line)
        if m and len(m.group(1)) <= level:
            current = m.group(2) if len(m.group(1)) == level else None
            if current is not None:
                body[current] = []
            continue
        if current is not None:
            body[current].append(line)
    return {k: "\n".join(v) for k, v in body.items()}


def first_column_keys(section_text: str) -> set[str]:
    """The backticked names in the first column of every table row (header rows skipped)."""
    keys = set()
    for line in section_text.splitlines():
        line = line.strip()
        if not line.startswith("|") or set(line) <= set("|-: "):
            continue
        first = line.replace("\\|", "/").strip("|").split("|")[0]
        keys.update(re.findall(r"`([^`]+)`", first))
    return keys


LINK = re.compile(r"(?<!\!)\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|!\[[^\]]*\]\(([^)\s]+)\)")


def links(text: str) -> list[str]:
    """Every link and image target outside code blocks and inline code."""
    prose = re.sub(r"`[^`\n]*`", "", strip_code_blocks(text))
    return [a or b for a, b in LINK.findall(prose)]


def code_block(text: str, after_heading: str, lang: str) -> str:
    """The first fenced ``lang`` block after the heading titled ``after_heading``."""
    start = text.index(f"## {after_heading}\n")
    m = re.compile(rf"^```{lang}\n(.*?)^```", re.S | re.M).search(text, start)
    assert m, f"no ```{lang} block after '## {after_heading}'"
    return m.group(1)


def repo_markdown(root: Path) -> list[Path]:
    skip = {".git", ".venv", "node_modules", "__pycache__", ".pytest_cache"}
    return sorted(p for p in root.rglob("*.md") if not skip & set(p.relative_to(root).parts))
