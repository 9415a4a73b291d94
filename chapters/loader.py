"""Load the chapters: front matter, Markdown blocks, directives, quizzes, and computed numbers.

A chapter file is TOML front matter between ``+++`` lines, then Markdown. Two kinds of markup tie
the text to the calculators, so no computed number is ever typed in:

* ``{{ KIND arg=value ... [@step] [:format] }}`` inside text is replaced by that calculation's
  result (or the named step), e.g. ``{{ clip r=1.5 adv=2 @unclipped }}`` → ``3``.
* A line ``::: DIRECTIVE NAME args...`` places an interactive or computed block: ``sim``, ``lab``,
  ``table`` (a computed sweep), ``derivation`` (a worked calculation) or ``try`` (an experiment).

Quizzes live in ``quizzes/NN.toml``; their prompts, options and explanations may use ``{{ }}`` too.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from chapters.index import ChapterInfo, chapter_files, chapter_index  # noqa: F401 (re-exported)

_REF = re.compile(r"\{\{\s*(.+?)\s*\}\}")
DIRECTIVES = ("sim", "lab", "table", "derivation", "try")


class ChapterError(ValueError):
    """A chapter or quiz file is malformed, or a reference cannot be computed."""


@dataclass(frozen=True)
class Block:
    """One piece of a chapter: Markdown text, or a directive with its arguments."""

    kind: str  # "text" or one of DIRECTIVES
    text: str = ""  # Markdown for text blocks; NAME for sim/lab/try; KIND for table/derivation
    args: dict[str, str] = field(default_factory=dict)

    def derivation(self):
        """The Derivation behind a ``table`` or ``derivation`` block."""
        if self.kind == "table":
            return compute("clip-table" if self.text == "clip" else self.text, self.args)
        return compute(self.text, self.args)


@dataclass(frozen=True)
class Option:
    text: str
    why: str


@dataclass(frozen=True)
class Question:
    id: str
    prompt: str
    options: tuple[Option, ...]
    correct: int


@dataclass(frozen=True)
class Chapter:
    id: int
    slug: str
    title: str
    summary: str
    blocks: tuple[Block, ...]
    quiz: tuple[Question, ...]

    def directives(self, kind: str) -> list[Block]:
        return [b for b in self.blocks if b.kind == kind]


# --- computing references ------------------------------------------------------------------------


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def _scalar(args: dict[str, str], key: str, default: float | None = None) -> float | None:
    return float(args[key]) if key in args else default


def compute(kind: str, args: dict[str, str]):
    """Run the calculator a reference names, with its arguments as written in the chapter."""
    import calculators as calc

    a = dict(args)
    try:
        if kind == "ratio":
            return calc.ratio(_scalar(a, "new"), _scalar(a, "old"), logp_new=_scalar(a, "logp_new"),
                              logp_old=_scalar(a, "logp_old"), eps=_scalar(a, "eps", 0.2))
        if kind == "clip":
            return calc.clip(float(a["r"]), float(a["adv"]), _scalar(a, "eps", 0.2))
        if kind == "clip-table":
            return calc.clip_table(_floats(a["r"]), float(a["adv"]), _scalar(a, "eps", 0.2))
        if kind == "kl":
            if "gaussian" in a:
                (m1, s1), (m2, s2) = (_floats(g) for g in a["gaussian"].split(";"))
                return calc.kl_gaussian([m1], [s1], [m2], [s2], bits="bits" in a)
            return calc.kl(_floats(a["p"]) if "p" in a else None, _floats(a["q"]) if "q" in a else None,
                           logits_p=_floats(a["logits_p"]) if "logits_p" in a else None,
                           logits_q=_floats(a["logits_q"]) if "logits_q" in a else None,
                           temperature=_scalar(a, "temperature", 1.0), bits="bits" in a)
        if kind == "entropy":
            if "gaussian" in a:
                return calc.entropy_gaussian(_floats(a["gaussian"]), alpha=_scalar(a, "alpha"))
            return calc.entropy(_floats(a["p"]) if "p" in a else None,
                                logits=_floats(a["logits"]) if "logits" in a else None,
                                temperature=_scalar(a, "temperature", 1.0), alpha=_scalar(a, "alpha"))
        if kind == "returns":
            return calc.returns(_floats(a["rewards"]), _floats(a["values"]) if "values" in a else None,
                                _scalar(a, "gamma", 0.99), _scalar(a, "lam", 0.95),
                                _scalar(a, "last_value", 0.0))
        if kind == "npg":
            fisher = [_floats(row) for row in a["fisher"].split(";")]
            return calc.npg(fisher, _floats(a["grad"]), _scalar(a, "delta", 0.01),
                            _scalar(a, "alpha", 0.1))
        if kind == "td3-target":
            return calc.td3_target(float(a["r"]), _scalar(a, "gamma", 0.99), float(a["q1"]),
                                   float(a["q2"]), a.get("done", "false") in ("1", "true", "yes"))
        if kind == "sac-target":
            return calc.sac_target(float(a["r"]), _scalar(a, "gamma", 0.99), float(a["q1"]),
                                   float(a["q2"]), float(a["alpha"]), float(a["logp"]),
                                   a.get("done", "false") in ("1", "true", "yes"))
        if kind == "action-grad":
            return calc.action_grad(_floats(a["action"]), _floats(a["target"]),
                                    _floats(a["curvature"]), c=_scalar(a, "c", 0.0),
                                    lr=_scalar(a, "lr", 0.1))
    except (KeyError, ValueError) as exc:
        raise ChapterError(f"{kind} {args}: {exc}") from exc
    raise ChapterError(f"unknown calculator {kind!r}")


def _format(value: Any, spec: str | None, display: str) -> str:
    from calculators import fmt

    if spec is None:
        return display
    if isinstance(value, list | tuple):
        return "(" + ", ".join(_format(v, spec, fmt(v)) for v in value) + ")"
    if isinstance(value, bool | str):
        return fmt(value)
    return format(value, spec).replace("-", "−")


def parse_reference(body: str) -> tuple[str, dict[str, str], str | None, str | None]:
    """'clip r=1.5 adv=2 @grad :.2f' -> ('clip', {'r': '1.5', 'adv': '2'}, 'grad', '.2f')."""
    kind, *words = body.split()
    args: dict[str, str] = {}
    step = spec = None
    for word in words:
        if word.startswith("@"):
            step = word[1:]
        elif word.startswith(":"):
            spec = word[1:]
        elif "=" in word:
            key, _, value = word.partition("=")
            args[key] = value
        else:
            args[word] = "true"
    return kind, args, step, spec


@cache
def _resolve(body: str) -> str:
    kind, args, step, spec = parse_reference(body)
    derivation = compute(kind, args)
    try:
        chosen = derivation.step(step) if step else derivation.result
    except KeyError as exc:
        raise ChapterError(f"{{{{ {body} }}}}: {exc}") from exc
    return _format(chosen.value, spec, chosen.display)


def render_text(text: str) -> str:
    """Replace every ``{{ ... }}`` in ``text`` by its computed value."""
    return _REF.sub(lambda m: _resolve(m.group(1)), text)


# --- parsing files -------------------------------------------------------------------------------


def parse_chapter(source: str, quiz_source: str | None = None, name: str = "<chapter>") -> Chapter:
    if not source.startswith("+++"):
        raise ChapterError(f"{name}: missing +++ front matter")
    _, front, body = source.split("+++", 2)
    meta = tomllib.loads(front)
    blocks: list[Block] = []
    buffer: list[str] = []
    in_fence = False

    def flush() -> None:
        text = "\n".join(buffer).strip("\n")
        if text.strip():
            blocks.append(Block("text", render_text(text)))
        buffer.clear()

    for line in body.splitlines():
        if line.startswith("```"):
            in_fence = not in_fence
        if not in_fence and line.startswith("::: "):
            flush()
            kind, *rest = line[4:].split()
            if kind not in DIRECTIVES or not rest:
                raise ChapterError(f"{name}: bad directive {line!r}")
            args = {}
            for word in rest[1:]:
                key, _, value = word.partition("=")
                args[key] = value
            block = Block(kind, rest[0], args)
            if kind in ("table", "derivation"):
                block.derivation()  # fail at load time, not when the learner scrolls there
            blocks.append(block)
        else:
            buffer.append(line)
    flush()
    quiz: tuple[Question, ...] = ()
    if quiz_source is not None:
        quiz = parse_quiz(quiz_source, name)
    try:
        return Chapter(int(meta["id"]), meta["slug"], meta["title"], meta.get("summary", ""),
                       tuple(blocks), quiz)
    except KeyError as exc:
        raise ChapterError(f"{name}: front matter lacks {exc}") from exc


def parse_quiz(source: str, name: str = "<quiz>") -> tuple[Question, ...]:
    data = tomllib.loads(source)
    questions = []
    for q in data.get("questions", []):
        options = tuple(Option(render_text(o["text"]), render_text(o["why"])) for o in q["options"])
        correct = int(q["correct"])
        if not 0 <= correct < len(options):
            raise ChapterError(f"{name}: question {q.get('id')} has no option {correct}")
        questions.append(Question(q["id"], render_text(q["prompt"]), options, correct))
    return tuple(questions)


@cache
def load_chapters() -> tuple[Chapter, ...]:
    """All chapters shipped in this package, in order."""
    chapters = [parse_chapter(source, quiz, name) for name, source, quiz in chapter_files()]
    ids = [c.id for c in chapters]
    if ids != list(range(len(chapters))):
        raise ChapterError(f"chapter ids must run 0..n-1 in file order, got {ids}")
    return tuple(chapters)


def find_chapter(key: str | int) -> Chapter:
    """A chapter by number or slug (or a unique slug prefix)."""
    chapters = load_chapters()
    text = str(key).strip().lower()
    if text.isdigit() and int(text) < len(chapters):
        return chapters[int(text)]
    matches = [c for c in chapters if c.slug == text] or [c for c in chapters if c.slug.startswith(text)]
    if len(matches) == 1:
        return matches[0]
    raise KeyError(text)
