"""The chapter list for the home screen, read fast: front matter and counts, nothing computed.

Kept apart from ``chapters.loader`` (which resolves every number through the calculators) so the
tutor's first screen costs only a few file reads.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cache
from importlib import resources

_DIRECTIVE_LINE = re.compile(r"^::: (sim|lab) ", re.M)
_QUESTION_LINE = re.compile(r"^\[\[(questions|fresh)\]\]", re.M)
_FRONT_LINE = re.compile(r"^(\w+)\s*=\s*(.+?)\s*$", re.M)


@dataclass(frozen=True)
class ChapterInfo:
    """What the home screen lists, read without computing any number."""

    id: int
    slug: str
    title: str
    summary: str
    parts: int  # simulations plus labs
    questions: int  # written and fresh-number questions


def chapter_files() -> list[tuple[str, str, str | None]]:
    """(file name, chapter source, quiz source or None) for every chapter, in file order."""
    root = resources.files("chapters")
    out = []
    for entry in sorted(root.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".md") and entry.name[:2].isdigit():
            quiz_file = root / "quizzes" / f"{entry.name[:2]}.toml"
            quiz = quiz_file.read_text(encoding="utf-8") if quiz_file.is_file() else None
            out.append((entry.name, entry.read_text(encoding="utf-8"), quiz))
    return out


def front_matter(text: str) -> dict:
    """The ``key = value`` lines of a front matter: integers and double-quoted strings (which
    TOML and JSON write alike) are read directly; anything else goes to the full TOML parser."""
    data: dict = {}
    for key, value in _FRONT_LINE.findall(text):
        try:
            data[key] = json.loads(value)
        except json.JSONDecodeError:
            import tomllib

            return tomllib.loads(text)
    return data


@cache
def chapter_index() -> tuple[ChapterInfo, ...]:
    """The chapters' front matter and counts, fast (no references resolved)."""
    infos = []
    for _name, source, quiz in chapter_files():
        _, front, body = source.split("+++", 2)
        meta = front_matter(front)
        # questions are counted, not parsed: the full parse waits for the chapter
        questions = len(_QUESTION_LINE.findall(quiz)) if quiz else 0
        infos.append(ChapterInfo(int(meta["id"]), meta["slug"], meta["title"], meta.get("summary", ""),
                                 len(_DIRECTIVE_LINE.findall(body)), questions))
    return tuple(infos)
