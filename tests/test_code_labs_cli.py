"""`tutor lab` on the command line: the checks through the sandbox process, exit codes, hints,
reset with a backup, watch, refusing to train, and the learner's files left alone."""

import os
import subprocess
import sys
import threading
import time

import pytest
from lab_mistakes import WRONG
from typer.testing import CliRunner

from tutor.cli.main import app
from tutor.labs import files
from tutor.labs.catalog import ORDER, lab
from tutor.labs.checks import cases_for


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("RL_TUTOR_LAB_LIMIT", "1")
    monkeypatch.delenv("EDITOR", raising=False)
    monkeypatch.delenv("VISUAL", raising=False)
    return tmp_path


def tutor(*args):
    return CliRunner().invoke(app, list(args))


def write(name, text):
    return files.write(lab(name), text)


def _listed_at(monkeypatch, columns):
    """`tutor lab list` as a terminal ``columns`` wide shows it."""
    import tutor.cli.lab as lab_cli

    monkeypatch.setattr(lab_cli, "_terminal_width", lambda: columns)
    return tutor("lab", "list").output.splitlines()


def test_list_open_and_bad_names(home, monkeypatch):
    out = tutor("lab", "list")
    assert out.exit_code == 0
    rows = [line.split() for line in out.output.splitlines()[1:len(ORDER) + 1]]
    assert [row[0] for row in rows] == list(ORDER) and len(ORDER) >= 14
    kinds = {row[0]: row[1] for row in rows}
    assert set(kinds.values()) == {"write", "debug"}
    assert sum(kind == "debug" for kind in kinds.values()) >= 3
    assert kinds["debug-ppo"] == "debug" and kinds["clip"] == "write"
    assert all(row[2:4] == ["ch", str(lab(row[0]).chapter)] for row in rows)
    narrow = _listed_at(monkeypatch, 80)
    assert max(len(line) for line in narrow[1:]) <= 80  # the first names the folder, as long as it is
    import tutor.cli.lab as lab_cli

    real = lab_cli.standing
    monkeypatch.setattr(lab_cli, "standing", lambda *a: "solved before, changed since the last check")
    assert max(len(line) for line in _listed_at(monkeypatch, 80)[1:]) <= 80
    monkeypatch.setattr(lab_cli, "standing", real)
    for name in ORDER:  # each lab's row, then its title under it where the row is too long
        row = next(i for i, line in enumerate(narrow) if line.split()[:1] == [name])
        assert lab(name).title in narrow[row] or narrow[row + 1].strip() == lab(name).title
    opened = tutor("lab", "open", "clip")
    path = home / "labs" / "clip.py"
    assert opened.exit_code == 0 and opened.output.strip() == str(path)
    assert path.read_text() == lab("clip").template()
    for args in (("lab", "check", "clipp"), ("lab", "open", "nope"), ("lab", "hint", "x")):
        bad = tutor(*args)
        assert bad.exit_code == 2
        assert "tutor: error: NAME: no code lab" in bad.stderr
    no_editor = tutor("lab", "open", "clip", "--edit")
    assert no_editor.exit_code == 2 and "set $EDITOR" in no_editor.stderr


@pytest.mark.parametrize("name", [n for n in ORDER if not lab(n).debug])
def test_reference_passes_through_the_cli(home, name):
    write(name, lab(name).solution())
    out = tutor("lab", "check", name, "--numpy-only")
    assert out.exit_code == 0, out.output
    assert f"All {len(out.output.splitlines()) - 1} checks pass under numpy" in out.output


def test_solved_with_jax_is_recorded_in_progress(home):
    write("clip", lab("clip").solution())
    out = tutor("lab", "check", "clip")
    assert out.exit_code == 0
    assert "the code runs under jax.numpy too. Lab solved." in out.output
    listed = tutor("lab", "list").output
    assert any(line.split()[:6] == ["clip", "write", "ch", "5", "solved", "✓"]
               for line in listed.splitlines())
    summary = tutor("progress").output
    assert f"code labs solved: clip (1 of {len(ORDER)})" in summary


def test_a_lab_solved_before_and_broken_since_says_so(home):
    write("clip", lab("clip").solution())
    assert tutor("lab", "check", "clip").exit_code == 0
    write("clip", WRONG["clip"][1][1])  # the min forgotten: some checks fail
    out = tutor("lab", "check", "clip")
    assert out.exit_code == 1
    passed = int(out.output.split(" of 16 checks pass.")[0].rsplit("\n", 1)[-1])
    row = next(line for line in tutor("lab", "list").output.splitlines()
               if line.split()[:1] == ["clip"])
    assert f"solved before, now {passed}/16" in row
    assert f"clip (solved before, now {passed}/16)" in tutor("progress").output


# three typical mistakes of every write lab through the sandbox process (each check starts one,
# about half a second); test_code_labs.py runs every one of them in-process
THREE = [(n, m, t) for n, items in WRONG.items() for m, t in items[:3]]


@pytest.mark.parametrize(("name", "mistake", "text"), THREE,
                         ids=[f"{n}-{m}" for n, m, _ in THREE])
def test_typical_mistake_fails_through_the_cli(home, name, mistake, text):
    write(name, text)
    out = tutor("lab", "check", name)
    assert out.exit_code == 1
    assert f"hint: {lab(name).mistakes[mistake]}" in out.output
    assert "checks pass." in out.output
    assert files.path_of(lab(name)).read_text() == text  # nothing of the file is touched


def test_each_failure_mode_is_one_clear_message_and_the_file_is_kept(home):
    cases = {
        "loop": ("clip", "def clipped_surrogate(xp, r, A, eps):\n    while True:\n        pass\n\n"
                 "\ndef zero_gradient(xp, r, A, eps):\n    return A == 0\n",
                 "an endless loop? Stopped after 1 s at line 2 in clipped_surrogate: while True:"),
        "syntax": ("clip", "def clipped_surrogate(xp, r, A, eps):\n    return (r\n",
                   "SyntaxError at line 2, column 12: '(' was never closed"),
        "raise": ("clip", "def clipped_surrogate(xp, r, A, eps):\n    return 1 / 0\n\n\n"
                  "def zero_gradient(xp, r, A, eps):\n    return A == 0\n",
                  "ZeroDivisionError: division by zero at line 2 in clipped_surrogate: "
                  "return 1 / 0"),
        "top level": ("cg", "import time\nwhile True:\n    time.sleep(0.01)\n",
                      "an endless loop outside the functions? The file's top level ran for more "
                      "than 1 s at line 3: time.sleep(0.01)"),
    }
    for what, (name, text, message) in cases.items():
        write(name, text)
        started = time.monotonic()
        out = tutor("lab", "check", name)
        assert out.exit_code == 1, what
        assert message in out.output, (what, out.output)
        assert "Traceback" not in out.output
        assert time.monotonic() - started < 10, what
        assert files.path_of(lab(name)).read_text() == text, what


def test_hints_one_at_a_time_and_the_solution_after_two_asks(home):
    from calculators.registry import calculator, parse_line

    ladder = lab("gae").hints
    for i, hint in enumerate(ladder, 1):
        out = tutor("lab", "hint", "gae")
        assert out.output.startswith(f"Hint {i} of 3: {hint}")
    worked = tutor("lab", "hint", "gae").output
    assert worked.startswith("Hint 3 of 3: one case worked by the calculator (tutor calc returns")
    name, args = parse_line(lab("gae").worked)
    assert calculator(name).run(args).to_plain() in worked
    assert "tutor lab hint gae --solution, asked twice" in worked
    assert "That was the last hint" in tutor("lab", "hint", "gae").output
    first = tutor("lab", "hint", "gae", "--solution").output
    assert "Ask once more" in first and "def gae" not in first
    second = tutor("lab", "hint", "gae", "--solution").output
    assert lab("gae").solution() in second


def test_reset_keeps_the_old_file_and_progress_reset_leaves_files_alone(home):
    mine = "def clipped_surrogate(xp, r, A, eps):\n    return r  # my attempt\n"
    write("clip", mine)
    out = tutor("lab", "reset", "clip")
    backup = home / "labs" / "clip.backup-1.py"
    assert out.exit_code == 0 and str(backup) in out.output
    assert backup.read_text() == mine
    assert files.path_of(lab("clip")).read_text() == lab("clip").template()
    write("gae", mine)
    cleared = tutor("progress", "--reset")
    assert cleared.exit_code == 0 and "are kept" in cleared.output
    assert files.path_of(lab("gae")).read_text() == mine


def test_train_refuses_code_that_passes_no_check_and_labs_that_do_not_train(home):
    refused = tutor("lab", "train", "clip", "--headless")
    assert refused.exit_code == 1
    assert "Refused: your code passes none of the 16 checks" in refused.output
    assert "`tutor lab check clip` says why" in refused.output
    write("td3-target", "def td3_target(xp, r, gamma, done, q1, q2):\n    return r * 0 - 1\n\n\n"
                        "def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):\n"
                        "    return mu_next * 0 + 7\n")
    wrong = tutor("lab", "train", "td3-target", "--headless")
    assert wrong.exit_code == 1 and "Refused: your code passes none" in wrong.output
    assert not (home / "runs").exists()  # nothing started
    other = tutor("lab", "train", "cg")
    assert other.exit_code == 2
    trainable = ", ".join(n for n in ORDER if lab(n).trains)
    assert f"the cg lab does not train an agent; these do: {trainable}" in other.stderr
    assert "line-search" in trainable and "debug-sac" in trainable


def test_watch_checks_again_when_the_file_changes(home):
    write("clip", WRONG["clip"][0][1])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.Popen([sys.executable, "-m", "tutor", "lab", "watch", "clip", "--times",
                             "2", "--interval", "0.1"], stdout=subprocess.PIPE, text=True, env=env)
    first = []

    def read():
        for line in proc.stdout:
            first.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.monotonic() + 20
    while not any("Watching" in line for line in first) and time.monotonic() < deadline:
        time.sleep(0.1)
    write("clip", WRONG["clip"][1][1])
    assert proc.wait(timeout=30) == 0
    reader.join(timeout=5)
    text = "".join(first)
    assert text.count("── checking clip.py") == 2
    assert "hint: You clipped the advantage" in text
    assert "hint: You returned the clipped term alone" in text


def test_an_unwritten_function_is_one_line_and_a_terminal_gets_whole_words(home, monkeypatch):
    piped = tutor("lab", "check", "clip", "--numpy-only")
    assert piped.exit_code == 1
    lines = piped.output.splitlines()
    for function in ("clipped_surrogate", "zero_gradient"):
        mine = [line for line in lines if function in line and "not written yet" in line]
        cases = sum(c.function == function for c in cases_for("clip"))
        assert mine == [f"· {function}: not written yet (the body still raises "
                        f"NotImplementedError); its {cases} checks wait for it"]
    narrow = _listed_check_at(monkeypatch, 50)  # a word longer than that (the path) stays whole
    assert all(len(line) <= 50 or len(line.split()) == 1 for line in narrow), narrow
    assert " ".join(" ".join(narrow).split()) == " ".join(" ".join(lines).split())


def _listed_check_at(monkeypatch, columns):
    import tutor.cli.lab as lab_cli

    monkeypatch.setattr(lab_cli, "_terminal_width", lambda: columns)
    return tutor("lab", "check", "clip", "--numpy-only").output.splitlines()
