"""The learner's progress: chapters read, simulations tried, labs solved, quiz answers, position.

Questions with fresh numbers are drawn from ``quiz_seed`` (made once, at random, and saved) and
each question's attempt number (``attempts``), so a restart shows the same numbers and a retry
draws the next ones. A code lab keeps its latest check beside "solved once" (a lab that broke
again says so); a lab worked by hand keeps its seed and the cells answered right.

Stored as JSON in the XDG state directory (``$XDG_STATE_HOME/rl-tutor/progress.json``), written
atomically (a temp file in the same folder, then ``os.replace``), so a crash mid-write never leaves
a half file. A file that cannot be read or parsed is moved aside to ``progress.json.corrupt-N``
with a one-line notice, and the tutor starts fresh.

Two tutors open at once (two terminals, or `tutor lab check` beside the TUI) do not overwrite each
other: ``save`` merges three ways, under a lock, what this process loaded or last saved (the
base), what it holds now and what the file holds now. What only one side changed keeps that
change; where both changed the same value this process's wins, except the lists of things done
(simulations tried, tasks solved, cells answered right), which take both sides' entries, and the
hints seen, which keep the larger count. The merged result is what is written, and what this
process holds afterwards (in the same records the screens were handed).
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

VERSION = 1


def state_dir() -> Path:
    from platformdirs import user_state_dir

    return Path(user_state_dir("rl-tutor", appauthor=False))


def default_path() -> Path:
    return state_dir() / "progress.json"


class ProgressPathError(ValueError):
    """The progress file's place cannot hold it: a directory is there, or a parent is a file."""


def check_path(path: Path) -> None:
    """Raise ProgressPathError (its message names the path and the problem) unless ``path`` is a
    regular file or can be made one."""
    if path.exists() and not path.is_file():
        raise ProgressPathError(f"{path} is not a file (a directory or a device is there); "
                                "move it away to keep your progress")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ProgressPathError(f"{parent} is not a directory, so {path} cannot be made "
                                "(check XDG_STATE_HOME)")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the new one, never half
    (the run directories' writer, with the parent made first)."""
    from algorithms.rundir import write_atomic

    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, text.encode("utf-8"))


@dataclass
class ChapterProgress:
    read: bool = False
    sims: list[str] = field(default_factory=list)
    labs: dict[str, list[str]] = field(default_factory=dict)  # lab slug -> solved task ids
    quiz: dict[str, int] = field(default_factory=dict)  # question id -> chosen option
    quiz_correct: dict[str, bool] = field(default_factory=dict)
    attempts: dict[str, int] = field(default_factory=dict)  # fresh question id -> attempt number
    scroll: float = 0.0

    def score(self, total: int) -> tuple[int, int]:
        return sum(1 for ok in self.quiz_correct.values() if ok), total


def parts_tried(chapter: ChapterProgress | None) -> int:
    """How many of a chapter's simulations and hand labs the learner has tried: a simulation
    once moved, a lab once touched (it is in ``labs``, solved tasks or none). The home screen's
    "N/M tried" and `tutor progress` both count with this."""
    if chapter is None:
        return 0
    return len(chapter.sims) + len(chapter.labs)


def text_digest(text: str) -> str:
    """A short fingerprint of a lab file's text: tells whether it changed since its last check."""
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass
class LastCheck:
    """The outcome of a code lab's latest check: cases passed of all, solved (every case and
    jax.numpy), and the digest of the text it checked ("" when unknown)."""

    passed: int
    total: int
    solved: bool
    digest: str = ""


@dataclass
class CodeLabProgress:
    """A code lab: solved once (every check passes, under jax.numpy too), hints seen, solution
    asks, and the latest check, so a lab solved once and broken since says so."""

    solved: bool = False
    hints: int = 0
    solution_asks: int = 0
    last: LastCheck | None = None

    def record_check(self, passed: int, total: int, solved: bool, text: str | None = None) -> None:
        """Remember a check's outcome (a solve stays in ``solved`` whatever comes after)."""
        self.last = LastCheck(passed, total, solved, text_digest(text) if text is not None else "")
        self.solved = self.solved or solved

    def status(self, text: str | None = None, started: bool = False) -> str:
        """One line for the lab's standing: "solved ✓", "solved before, now 10/16", "10/16",
        "started" or "not started". ``text`` is the file as it is now: if it is not the text
        the last check saw, the line says the file changed since."""
        last = self.last
        changed = (last is not None and bool(last.digest) and text is not None
                   and text_digest(text) != last.digest)
        if self.solved:
            if last is None or (last.solved and not changed):
                return "solved ✓"
            if changed:
                return "solved before, changed since the last check"
            if not last.total:
                return "solved before, now it does not run"
            if last.passed == last.total:
                return f"solved before, now {last.passed}/{last.total} (jax.numpy fails)"
            return f"solved before, now {last.passed}/{last.total}"
        if last is not None and last.total and not changed:
            return f"{last.passed}/{last.total} checks pass"
        return "started" if started else "not started"


@dataclass
class HandLabProgress:
    """A lab worked by hand in a chapter: the seed its numbers were drawn from, the cells
    answered right as (row, cell), and the row it was on, so reopening it shows the same rows."""

    seed: int
    right: list[tuple[int, str]] = field(default_factory=list)
    row: int = 0


@dataclass
class Progress:
    """Everything saved between sessions; ``notice`` says if a bad file was moved aside.

    The code labs' files themselves are not progress: they live in the user data directory
    (``tutor.labs.files``) and a reset leaves them alone.
    """

    path: Path
    chapters: dict[int, ChapterProgress] = field(default_factory=dict)
    last_chapter: int | None = None
    notice: str = ""
    writable: bool = True  # False when the file's place cannot hold it: nothing is saved
    #: the seed of every question with fresh numbers (with each question's attempt number)
    quiz_seed: int = field(default_factory=lambda: new_seed())
    code_labs: dict[str, CodeLabProgress] = field(default_factory=dict)
    hand_labs: dict[str, HandLabProgress] = field(default_factory=dict)  # by the lab's slug
    #: the file's JSON as this process last read or wrote it ({} for none): the merge's base
    _base: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    # --- loading and saving -------------------------------------------------------------------
    @classmethod
    def load(cls, path: Path | None = None) -> Progress:
        path = path or default_path()
        try:
            check_path(path)
        except ProgressPathError as exc:
            return cls(path, notice=f"Progress is not saved this session: {exc}.", writable=False)
        if not path.exists():
            return cls(path)
        try:
            progress = cls.from_dict(path, json.loads(path.read_text(encoding="utf-8")))
            progress._base = json.loads(json.dumps(progress.to_dict()))  # a copy, not the live lists
            return progress
        except (OSError, ValueError, TypeError, AttributeError) as exc:
            aside = _aside_name(path)
            try:
                os.replace(path, aside)
                where = f"moved to {aside.name}"
            except OSError:
                where = "left in place"
            reason = exc.__class__.__name__
            return cls(path, notice=f"Progress file was unreadable ({reason}); {where}. Starting fresh.")

    @classmethod
    def from_dict(cls, path: Path, data: Any) -> Progress:
        """The progress a saved file's JSON holds (ValueError, TypeError or AttributeError if it
        is not one)."""
        if not isinstance(data, dict) or data.get("version") != VERSION:
            raise ValueError("unknown format")
        chapters = {}
        for key, value in data.get("chapters", {}).items():
            chapters[int(key)] = ChapterProgress(
                read=bool(value.get("read", False)),
                sims=[str(s) for s in value.get("sims", [])],
                labs={str(k): [str(t) for t in v] for k, v in value.get("labs", {}).items()},
                quiz={str(k): int(v) for k, v in value.get("quiz", {}).items()},
                quiz_correct={str(k): bool(v) for k, v in value.get("quiz_correct", {}).items()},
                attempts={str(k): int(v) for k, v in value.get("attempts", {}).items()},
                scroll=float(value.get("scroll", 0.0)),
            )
        code_labs = {str(k): _code_lab(v) for k, v in data.get("code_labs", {}).items()}
        hand_labs = {str(k): h for k, v in data.get("hand_labs", {}).items()
                     if (h := _hand_lab(v)) is not None}
        last = data.get("last_chapter")
        seed = data.get("quiz_seed")
        return cls(path, chapters, int(last) if last is not None else None,
                   quiz_seed=new_seed() if seed is None else int(seed), code_labs=code_labs,
                   hand_labs=hand_labs)

    def to_dict(self) -> dict[str, Any]:
        return {
            "version": VERSION,
            "last_chapter": self.last_chapter,
            "quiz_seed": self.quiz_seed,
            "chapters": {str(k): _chapter_dict(c) for k, c in sorted(self.chapters.items())},
            "code_labs": {k: _code_lab_dict(c) for k, c in sorted(self.code_labs.items())},
            "hand_labs": {k: {"seed": h.seed, "right": [list(x) for x in sorted(h.right)],
                              "row": h.row}
                          for k, h in sorted(self.hand_labs.items())},
        }

    def save(self) -> None:
        """Write the progress, merged with what another tutor saved meanwhile (module docstring)."""
        if not self.writable:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with _locked(self.path):
            ours = self.to_dict()
            theirs = self._on_disk()
            merged = ours if theirs is None else {**merge3(self._base, ours, theirs), "version": VERSION}
            if merged != ours:
                try:
                    self._take(Progress.from_dict(self.path, merged))
                    merged = self.to_dict()
                except (ValueError, TypeError, AttributeError):  # never expected: keep ours whole
                    merged = ours
            text = json.dumps(merged, indent=1) + "\n"
            atomic_write_text(self.path, text)
            self._base = json.loads(text)  # a copy: to_dict's lists are the live ones

    def claim(self) -> None:
        """A tutor that found no progress file writes one at once, under the save lock; if another
        tutor wrote one meanwhile, this one takes that file's progress instead. So two tutors
        started side by side share one quiz seed before either draws a question. Otherwise each
        would draw its own, and the one that saved second would change the other's fresh
        questions. Nothing to do for progress read from a file, or one that is not saved."""
        if not self.writable or self._base:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with _locked(self.path):
                try:
                    data = json.loads(self.path.read_text(encoding="utf-8"))
                    self._take(Progress.from_dict(self.path, data))
                    self._base = json.loads(json.dumps(self.to_dict()))
                    return
                except FileNotFoundError:
                    pass
                except (OSError, ValueError, TypeError, AttributeError):
                    return  # a file another tutor is writing badly: the first save merges as ever
                text = json.dumps(self.to_dict(), indent=1) + "\n"
                atomic_write_text(self.path, text)
                self._base = json.loads(text)
        except OSError:
            return  # not writable here: the first save says so, as before

    def _on_disk(self) -> dict[str, Any] | None:
        """The file's progress as saved now, if another process changed it since this one last
        read or wrote it; None when it did not, or when it cannot be read (this process's then
        stands, as it would have without the merge)."""
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            Progress.from_dict(self.path, data)  # only a file that loads is merged
        except FileNotFoundError:
            return {} if self._base else None  # reset meanwhile: what this process changed stays
        except (OSError, ValueError, TypeError, AttributeError):
            return None
        return None if data == self._base else data

    def _take(self, other: Progress) -> None:
        """Hold ``other``'s progress, in place: the screens keep the chapters' and labs' records
        (and their lists) they were handed, and those stay the ones saved."""
        self.last_chapter, self.quiz_seed = other.last_chapter, other.quiz_seed
        for name in ("chapters", "code_labs", "hand_labs"):
            _refresh(getattr(self, name), getattr(other, name))

    # --- updates ------------------------------------------------------------------------------
    def chapter(self, chapter_id: int) -> ChapterProgress:
        return self.chapters.setdefault(chapter_id, ChapterProgress())

    def visit(self, chapter_id: int) -> None:
        self.last_chapter = chapter_id
        self.chapter(chapter_id)

    def mark_read(self, chapter_id: int) -> None:
        self.chapter(chapter_id).read = True

    def try_sim(self, chapter_id: int, slug: str) -> None:
        sims = self.chapter(chapter_id).sims
        if slug not in sims:
            sims.append(slug)

    def solve_lab(self, chapter_id: int, slug: str, task: str) -> None:
        tasks = self.chapter(chapter_id).labs.setdefault(slug, [])
        if task not in tasks:
            tasks.append(task)

    def code_lab(self, name: str) -> CodeLabProgress:
        return self.code_labs.setdefault(name, CodeLabProgress())

    def solve_code_lab(self, name: str) -> None:
        self.code_lab(name).solved = True

    def hand_lab(self, slug: str) -> HandLabProgress:
        """The hand lab's record, made with a fresh seed the first time it is asked for."""
        if slug not in self.hand_labs:
            self.hand_labs[slug] = HandLabProgress(new_seed())
        return self.hand_labs[slug]

    def answer(self, chapter_id: int, question_id: str, option: int, correct: bool) -> None:
        ch = self.chapter(chapter_id)
        ch.quiz[question_id] = option
        ch.quiz_correct[question_id] = correct

    def clear_answer(self, chapter_id: int, question_id: str, attempt: int | None = None) -> None:
        """Forget an answer (a retry); a question with fresh numbers moves to ``attempt``."""
        ch = self.chapter(chapter_id)
        ch.quiz.pop(question_id, None)
        ch.quiz_correct.pop(question_id, None)
        if attempt is not None:
            ch.attempts[question_id] = attempt


def _refresh(old: Any, new: Any) -> Any:
    """``old`` made equal to ``new`` keeping the identity of every record, dict and list that
    both have (dataclass fields, dict entries and list contents are updated in place); returns
    what to hold: ``old`` where it could be updated, else ``new``."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in [k for k in old if k not in new]:
            del old[key]
        for key, value in new.items():
            old[key] = _refresh(old[key], value) if key in old else value
        return old
    if isinstance(old, list) and isinstance(new, list):
        old[:] = new
        return old
    if type(old) is type(new) and hasattr(old, "__dataclass_fields__"):
        for name in old.__dataclass_fields__:
            setattr(old, name, _refresh(getattr(old, name), getattr(new, name)))
        return old
    return new


#: The lists that record things done, which a merge unites (the last key of their path).
_UNITED = ("sims", "right")
#: Counts that only grow (hints seen, solutions asked for): a merge keeps the larger.
_GROWING = ("hints", "solution_asks")
_MISSING = object()


def merge3(base: Any, ours: Any, theirs: Any, path: tuple[str, ...] = ()) -> Any:
    """Three-way merge of two saved progress dicts that both started from ``base``: a side's
    change stands where the other side left a value as it was; where both changed one, ours
    stands, but the lists of things done (simulations, a lab's solved tasks, a hand lab's right
    cells) are united and the growing counts keep the larger. A record one side made since the
    base is merged against a fresh record's values; a dict one side does not have counts as
    emptied (a reset). ``_MISSING`` stands for a key a dict does not have."""
    if ours == theirs or theirs == base:
        return ours
    if ours == base:
        return theirs
    if isinstance(ours, dict) or isinstance(theirs, dict):
        if not all(isinstance(x, dict) or x is _MISSING for x in (ours, theirs)):
            return ours
        ours, theirs = ours if ours is not _MISSING else {}, theirs if theirs is not _MISSING else {}
        if (len(path) == 2 and path[0] == "hand_labs" and ours and theirs
                and ours.get("seed") != theirs.get("seed")):
            # two draws of the lab's rows: keep the one worked further, cells and all
            return ours if len(ours.get("right", [])) >= len(theirs.get("right", [])) else theirs
        if not isinstance(base, dict):
            base = _fresh_record(path)
        merged = {}
        for key in [*ours, *(k for k in theirs if k not in ours)]:
            value = merge3(base.get(key, _MISSING), ours.get(key, _MISSING),
                           theirs.get(key, _MISSING), (*path, key))
            if value is not _MISSING:
                merged[key] = value
        return merged
    if isinstance(ours, list) and isinstance(theirs, list) and _is_done_list(path):
        return theirs + [x for x in ours if x not in theirs]
    if (path and path[-1] in _GROWING and isinstance(ours, int) and isinstance(theirs, int)):
        return max(ours, theirs)
    return ours


def _fresh_record(path: tuple[str, ...]) -> dict[str, Any]:
    """What a record at ``path`` holds when it is made (a chapter's or a code lab's), as saved;
    {} elsewhere."""
    if len(path) == 2 and path[0] == "chapters":
        return _chapter_dict(ChapterProgress())
    if len(path) == 2 and path[0] == "code_labs":
        return _code_lab_dict(CodeLabProgress())
    return {}


def _is_done_list(path: tuple[str, ...]) -> bool:
    """Whether ``path`` names a list of things done: a chapter's ``sims``, a lab's solved tasks
    (``chapters/N/labs/SLUG``), a hand lab's ``right``."""
    return bool(path) and (path[-1] in _UNITED or (len(path) >= 2 and path[-2] == "labs"))


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path``'s lock file (``progress.json.lock``) where the
    platform has ``fcntl``; elsewhere the merge runs unlocked."""
    try:
        import fcntl
    except ImportError:  # Windows: no advisory locks here
        yield
        return
    with open(path.with_name(path.name + ".lock"), "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _code_lab(data: dict) -> CodeLabProgress:
    """A code lab's record as saved; a file from before ``last`` existed loads with none."""
    last = data.get("last")
    try:
        check = LastCheck(int(last["passed"]), int(last["total"]), bool(last["solved"]),
                          str(last.get("digest", "")))
    except (KeyError, TypeError, ValueError, AttributeError):
        check = None  # none yet, or a damaged one: the next check writes it again
    return CodeLabProgress(bool(data.get("solved", False)), int(data.get("hints", 0)),
                           int(data.get("solution_asks", 0)), check)


def _hand_lab(data: dict) -> HandLabProgress | None:
    """A hand lab's record as saved; a damaged one is dropped (the lab draws new rows), not the
    whole file."""
    try:
        return HandLabProgress(int(data["seed"]), [(int(i), str(c)) for i, c in data.get("right", [])],
                               int(data.get("row", 0)))
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def _chapter_dict(c: ChapterProgress) -> dict[str, Any]:
    return {"read": c.read, "sims": c.sims, "labs": c.labs, "quiz": c.quiz,
            "quiz_correct": c.quiz_correct, "attempts": c.attempts, "scroll": c.scroll}


def _code_lab_dict(c: CodeLabProgress) -> dict[str, Any]:
    out: dict[str, Any] = {"solved": c.solved, "hints": c.hints, "solution_asks": c.solution_asks}
    if c.last is not None:
        out["last"] = {"passed": c.last.passed, "total": c.last.total, "solved": c.last.solved,
                       "digest": c.last.digest}
    return out


def new_seed() -> int:
    """A fresh seed for the questions with fresh numbers."""
    import secrets

    return secrets.randbits(32)


def _aside_name(path: Path, why: str = "corrupt") -> Path:
    """The first free ``progress.json.<why>-N`` beside ``path``."""
    n = 1
    while True:
        candidate = path.with_name(f"{path.name}.{why}-{n}")
        if not candidate.exists():
            return candidate
        n += 1


def reset(path: Path | None = None) -> Path | None:
    """Clear saved progress by moving the file aside, to ``progress.json.before-reset-N``, so a
    reset typed by mistake can be undone by renaming it back; the kept file's path, or None if
    there was no progress (ProgressPathError if the path is no file)."""
    path = path or default_path()
    check_path(path)
    if not path.exists():  # nor its folder, maybe: nothing to keep, and nowhere for a lock
        return None
    with _locked(path):  # not halfway through another tutor's save
        if not path.exists():
            return None
        kept = _aside_name(path, "before-reset")
        os.replace(path, kept)
        return kept
