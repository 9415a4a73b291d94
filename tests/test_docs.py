"""The pasted outputs in README.md and docs/*.md are what the commands print today.

A fenced block whose lines start with ``$ tutor ...`` is a transcript: each command is run again
in-process (Typer's runner, plain output at 80 columns, as a pipe shows it) and its output must
equal the lines pasted under it, byte for byte but for trailing spaces. A block that cannot be
replayed exactly (a training run's timings, a TUI capture, a path of the machine it ran on) says
so in a comment right above it, ``<!-- unchecked: why -->``, and is not run.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tutor.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
ENV = {"NO_COLOR": "1", "COLUMNS": "80", "TERM": "dumb"}


def transcripts(path: Path):
    """(line number, command, pasted output) for every checked transcript of ``path``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        if not lines[i].startswith("```"):
            i += 1
            continue
        start, body = i, []
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        i += 1
        if not body or not body[0].startswith("$ tutor "):
            continue
        above = "\n".join(lines[max(0, start - 2):start])
        if "<!-- unchecked:" in above:
            continue
        command, output = None, []
        for _n, line in enumerate(body):
            if line.startswith("$ tutor "):
                if command is not None:
                    yield start + 1, command, output
                command, output = line[2:], []
            else:
                output.append(line)
        yield start + 1, command, output


def run(command: str) -> list[str]:
    """What ``command`` prints, as lines (``| head -N`` keeps the first N)."""
    head = None
    match = re.fullmatch(r"(.*?)\s*\|\s*head -(\d+)", command)
    if match:
        command, head = match.group(1), int(match.group(2))
    args = shlex.split(command)
    assert args[0] == "tutor", command
    result = CliRunner().invoke(app, args[1:], env=ENV)
    out = [line.rstrip() for line in result.output.rstrip("\n").splitlines()]
    return out[:head] if head is not None else out


CASES = [(path.relative_to(ROOT), line, command, output)
         for path in DOCS for line, command, output in transcripts(path)]


def test_the_docs_have_transcripts_to_check():
    assert len(CASES) >= 20 and {str(p) for p, *_ in CASES} >= {"docs/calculators.md"}


@pytest.mark.parametrize(("path", "line", "command", "output"), CASES,
                         ids=[f"{p}:{n}" for p, n, *_ in CASES])
def test_a_pasted_output_is_what_the_command_prints(path, line, command, output):
    assert run(command) == [line.rstrip() for line in output], f"{path}:{line}: {command}"
