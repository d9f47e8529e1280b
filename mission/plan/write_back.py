"""Write designed gains (and a graph rule) back into a scenario file's text, keeping its comments.

Text in, text out: each listed follower's ``[[vehicle]]`` table gets a ``gains = [C1, C2]`` line
right after its ``id`` (an old ``gains`` line in that table goes), and ``graph`` in
``[guidance]`` is set when asked. The caller loads the result again before writing it, so a
mistake here cannot leave a scenario that does not load.
"""

import re

_TABLE = re.compile(r"^\s*\[\[?\s*([A-Za-z_.]+)\s*\]\]?")
_ID = re.compile(r"^\s*id\s*=\s*(\d+)")
_GAINS = re.compile(r"^\s*gains\s*=")
_GRAPH = re.compile(r"^\s*graph\s*=")


def _blocks(text: str) -> list[tuple[str, list[str]]]:
    """(table name, its lines) in order; the lines before the first table have name ""."""
    blocks: list[tuple[str, list[str]]] = [("", [])]
    for line in text.splitlines(keepends=True):
        head = _TABLE.match(line)
        if head:
            blocks.append((head.group(1), []))
        blocks[-1][1].append(line)
    return blocks


def with_gains(text: str, gains: dict[int, tuple[float, float]], graph: str | None = None) -> str:
    """``text`` with ``gains[id]`` in each listed vehicle's table and, if given, ``graph`` set."""
    blocks = _blocks(text if text.endswith("\n") else text + "\n")
    out = []
    for name, lines in blocks:
        if name == "vehicle":
            ids = [int(m.group(1)) for m in map(_ID.match, lines) if m]
            vid = ids[0] if ids else None
            if vid in gains:
                lines = [ln for ln in lines if not _GAINS.match(ln)]
                at = next(k for k, ln in enumerate(lines) if _ID.match(ln)) + 1
                c1, c2 = gains[vid]
                lines.insert(at, f"gains = [{c1:g}, {c2:g}]   # designed: mission check --tune\n")
        elif name == "guidance" and graph is not None:
            kept = [ln for ln in lines if not _GRAPH.match(ln)]
            lines = kept[:1] + [f'graph = "{graph}"\n'] + kept[1:]
            graph = None
        out.append(lines)
    if graph is not None:  # no [guidance] table: add one before the first table
        out.insert(1, [f'[guidance]\ngraph = "{graph}"\n\n'])
    return "".join("".join(lines) for lines in out)
