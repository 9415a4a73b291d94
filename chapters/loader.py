"""Load the chapters: front matter, Markdown blocks, directives, quizzes, and computed numbers.

A chapter file is TOML front matter between ``+++`` lines, then Markdown. Two kinds of markup tie
the text to the calculators, so no computed number is ever typed in:

* ``{{ KIND arg=value ... [@step] [:format] }}`` inside text is replaced by that calculation's
  result (or the named step), e.g. ``{{ clip r=1.5 adv=2 @unclipped }}`` → ``3``.
* A line ``::: DIRECTIVE NAME args...`` places an interactive or computed block: ``sim``, ``lab``
  (a fill-in lab), ``code`` (a code lab, ``chapters/labs/NAME``), ``table`` (a computed sweep),
  ``derivation`` (a worked calculation) or ``try`` (an experiment).

Quizzes live in ``quizzes/NN.toml``: ``[[questions]]`` are written questions (prompts, options and
explanations may use ``{{ }}`` too; ``transfer = true`` marks one that applies the idea to a case the
text does not work), ``[[fresh]]`` names a template of ``calculators.questions`` whose numbers are
drawn anew on every attempt.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from chapters.index import ChapterInfo, chapter_files, chapter_index  # noqa: F401 (re-exported)

_REF = re.compile(r"\{\{\s*(.+?)\s*\}\}")
DIRECTIVES = ("sim", "lab", "code", "table", "derivation", "try")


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
        derivation = compute(self.text, self.args)
        if self.kind == "table" and not derivation.tables:
            raise ChapterError(f"::: table {self.text} {self.args}: this calculation has no table "
                               "(a sweep needs a list, e.g. r=0.9,1.0,1.1)")
        return derivation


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
    transfer: bool = False  # applies the chapter's idea to a case the text does not work
    fresh: bool = False  # drawn from a template; a retry draws new numbers


@dataclass(frozen=True)
class FreshQuestion:
    """A question whose numbers are drawn anew on every attempt (``calculators.questions``)."""

    id: str
    template: str

    def draw(self, seed: int, attempt: int) -> Question:
        """The question of this attempt: the same seed and attempt always give the same one."""
        from calculators.questions import draw

        d = draw(self.template, seed, attempt, salt=self.id)
        return Question(self.id, d.prompt, tuple(Option(c.text, c.why) for c in d.choices),
                        d.correct, fresh=True)


@dataclass(frozen=True)
class Chapter:
    id: int
    slug: str
    title: str
    summary: str
    blocks: tuple[Block, ...]
    quiz: tuple[Question, ...]  # the written questions
    fresh: tuple[FreshQuestion, ...] = ()  # then the questions with fresh numbers

    def directives(self, kind: str) -> list[Block]:
        return [b for b in self.blocks if b.kind == kind]

    @property
    def question_count(self) -> int:
        return len(self.quiz) + len(self.fresh)


# --- computing references ------------------------------------------------------------------------


def compute(kind: str, args: dict[str, str]):
    """Run the calculator a reference names, with its inputs as written in the chapter.

    The inputs are those of ``calculators.registry`` (the CLI's flags without dashes:
    ``logp_new=...``); the registry reads the text, so a chapter accepts what ``tutor calc`` does.
    """
    from calculators.registry import calculator

    try:
        calc = calculator(kind)
    except KeyError:
        raise ChapterError(f"unknown calculator {kind!r}") from None
    try:
        return calc.run(args)
    except ValueError as exc:
        raise ChapterError(f"{kind} {args}: {exc}") from exc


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
    """'clip r=1.5 adv=2 @grad :.2f' -> ('clip', {'r': '1.5', 'adv': '2'}, 'grad', '.2f').

    Everything but ``@step`` and ``:format`` is a calculator line, read by the registry.
    """
    from calculators.registry import parse_words, split_words

    try:
        kind, *words = split_words(body)
    except ValueError as exc:  # an unbalanced quote, or nothing at all
        raise ChapterError(f"{{{{ {body} }}}}: cannot read the reference ({exc})") from None
    step = next((w[1:] for w in words if w.startswith("@")), None)
    spec = next((w[1:] for w in words if w.startswith(":")), None)
    args = parse_words([w for w in words if not w.startswith(("@", ":"))])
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
            if kind == "code" and not _code_lab_exists(rest[0]):
                raise ChapterError(f"{name}: no code lab {rest[0]!r} in chapters/labs")
            blocks.append(block)
        else:
            buffer.append(line)
    flush()
    quiz: tuple[Question, ...] = ()
    fresh: tuple[FreshQuestion, ...] = ()
    if quiz_source is not None:
        quiz = parse_quiz(quiz_source, name)
        fresh = parse_fresh(quiz_source, name)
    try:
        return Chapter(int(meta["id"]), meta["slug"], meta["title"], meta.get("summary", ""),
                       tuple(blocks), quiz, fresh)
    except KeyError as exc:
        raise ChapterError(f"{name}: front matter lacks {exc}") from exc


def _code_lab_exists(name: str) -> bool:
    from importlib import resources

    return (resources.files("chapters") / "labs" / name / "lab.toml").is_file()


def parse_quiz(source: str, name: str = "<quiz>") -> tuple[Question, ...]:
    data = tomllib.loads(source)
    questions = []
    for q in data.get("questions", []):
        options = tuple(Option(render_text(o["text"]), render_text(o["why"])) for o in q["options"])
        correct = int(q["correct"])
        if not 0 <= correct < len(options):
            raise ChapterError(f"{name}: question {q.get('id')} has no option {correct}")
        questions.append(Question(q["id"], render_text(q["prompt"]), options, correct,
                                  transfer=bool(q.get("transfer", False))))
    return tuple(questions)


def parse_fresh(source: str, name: str = "<quiz>") -> tuple[FreshQuestion, ...]:
    """The ``[[fresh]]`` entries of a quiz file; an unknown template fails at load."""
    from calculators.questions import TEMPLATES

    out = []
    for entry in tomllib.loads(source).get("fresh", []):
        if entry.get("template") not in TEMPLATES:
            raise ChapterError(f"{name}: fresh question {entry.get('id')} names no template "
                               f"{entry.get('template')!r}; the templates: {', '.join(TEMPLATES)}")
        out.append(FreshQuestion(entry["id"], entry["template"]))
    return tuple(out)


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
