"""The README's generated blocks: text between two HTML comments that a script owns (the
results of each comparison, the model zoo), so no number in the README is typed by hand."""

from __future__ import annotations

from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def replace_block(start: str, end: str, text: str, readme: Path = README) -> None:
    """Replace what lies between the comments ``start`` and ``end`` in ``readme`` with
    ``text``; a README without the block is an error naming it (nothing is written)."""
    content = readme.read_text()
    if start not in content:
        raise SystemExit(f"{readme} has no block {start} ... {end}")
    head, rest = content.split(start, 1)
    if end not in rest:
        raise SystemExit(f"{readme}: the block {start} has no end {end}")
    readme.write_text(head + start + "\n" + text + end + rest.split(end, 1)[1])


def block(start: str, end: str, readme: Path = README) -> str:
    """The text of one generated block."""
    return readme.read_text().split(start + "\n", 1)[1].split(end, 1)[0]
