"""Two tutors open on one progress file: neither save loses what the other did (tutor/progress.py)."""

from __future__ import annotations

import json

from hypothesis import given, settings
from hypothesis import strategies as st

from tutor.progress import Progress, merge3, reset


def test_two_tutors_keep_each_others_work(tmp_path):
    path = tmp_path / "progress.json"
    first = Progress.load(path)
    first.answer(1, "q-old", 2, True)
    first.save()
    a, b = Progress.load(path), Progress.load(path)
    a.solve_lab(4, "clip-by-hand", "row-1")
    a.answer(1, "q-a", 0, False)
    a.code_lab("ppo-loss").record_check(10, 16, False, "text")
    a.save()
    b.try_sim(3, "fisher-ellipse")
    b.answer(1, "q-b", 1, True)
    b.solve_lab(4, "clip-by-hand", "row-2")
    b.save()
    a.mark_read(2)
    a.save()
    final = Progress.load(path)
    assert final.chapter(1).quiz == {"q-old": 2, "q-a": 0, "q-b": 1}
    assert final.chapter(3).sims == ["fisher-ellipse"]
    assert final.chapter(4).labs["clip-by-hand"] == ["row-1", "row-2"]  # both sides' tasks
    assert final.chapter(2).read and final.code_labs["ppo-loss"].last.passed == 10
    # the process that saved last holds the merged progress too
    assert a.to_dict() == final.to_dict()


def test_a_retry_is_not_undone_by_the_other_tutors_save(tmp_path):
    path = tmp_path / "progress.json"
    seed = Progress.load(path)
    seed.answer(5, "q", 3, False)
    seed.save()
    a, b = Progress.load(path), Progress.load(path)
    a.clear_answer(5, "q", attempt=1)  # "r": new numbers, the old answer forgotten
    a.save()
    b.visit(7)  # b never touched the answer: its copy is the old one
    b.save()
    final = Progress.load(path)
    assert "q" not in final.chapter(5).quiz and final.chapter(5).attempts == {"q": 1}
    assert final.last_chapter == 7


def test_where_both_changed_one_value_the_saving_tutor_wins(tmp_path):
    path = tmp_path / "progress.json"
    Progress.load(path).save()
    a, b = Progress.load(path), Progress.load(path)
    a.visit(2)
    a.answer(1, "q", 0, False)
    a.save()
    b.visit(6)
    b.answer(1, "q", 1, True)
    b.save()
    final = Progress.load(path)
    assert final.last_chapter == 6 and final.chapter(1).quiz == {"q": 1}


def test_records_the_screens_hold_stay_the_ones_saved(tmp_path):
    path = tmp_path / "progress.json"
    Progress.load(path).save()
    a, b = Progress.load(path), Progress.load(path)
    chapter, lab = a.chapter(1), a.code_lab("clip")  # as a screen keeps them
    sims = chapter.sims
    b.try_sim(1, "cliff")
    b.code_lab("clip").hints = 2
    b.save()
    a.answer(1, "q", 0, True)
    a.save()  # merges b's work into the records a's screens hold
    assert a.chapter(1) is chapter and chapter.sims is sims and sims == ["cliff"]
    assert a.code_lab("clip") is lab and lab.hints == 2
    lab.record_check(16, 16, True, "x")
    chapter.sims.append("ellipse")
    a.save()
    final = Progress.load(path)
    assert final.code_labs["clip"].solved and final.chapter(1).sims == ["cliff", "ellipse"]
    assert final.chapter(1).quiz == {"q": 0}


def test_a_reset_from_another_process_keeps_only_what_this_one_did_since(tmp_path):
    path = tmp_path / "progress.json"
    seed = Progress.load(path)
    seed.answer(1, "q", 0, True)
    seed.try_sim(2, "cliff")
    seed.save()
    open_tutor = Progress.load(path)
    assert reset(path)  # `tutor progress reset` in another terminal
    open_tutor.try_sim(3, "clip-curve")
    open_tutor.save()
    data = json.loads(path.read_text())
    assert data["version"] == 1
    final = Progress.load(path)
    assert final.chapter(3).sims == ["clip-curve"]
    assert 1 not in final.chapters and 2 not in final.chapters


def test_a_file_another_tutor_broke_is_written_over_with_this_ones_progress(tmp_path):
    path = tmp_path / "progress.json"
    a = Progress.load(path)
    a.try_sim(1, "cliff")
    a.save()
    path.write_text('{"version": 1, "chapters": {"x": ')  # a truncated write by something else
    a.try_sim(1, "ellipse")
    a.save()
    assert Progress.load(path).chapter(1).sims == ["cliff", "ellipse"]


def test_merge3_takes_each_sides_change_and_unites_lists_of_things_done():
    base = {"chapters": {"1": {"sims": ["a"], "quiz": {"q": 1}, "scroll": 0.0}}}
    ours = {"chapters": {"1": {"sims": ["a", "b"], "quiz": {}, "scroll": 0.5}}}
    theirs = {"chapters": {"1": {"sims": ["a", "c"], "quiz": {"q": 1, "r": 2}, "scroll": 0.9}}}
    assert merge3(base, ours, theirs) == {
        "chapters": {"1": {"sims": ["a", "c", "b"], "quiz": {"r": 2}, "scroll": 0.5}}}
    # a record both made since the base: each field against a fresh record's value
    ours = {"code_labs": {"clip": {"solved": False, "hints": 1, "solution_asks": 0}}}
    theirs = {"code_labs": {"clip": {"solved": True, "hints": 3, "solution_asks": 0}}}
    assert merge3({}, ours, theirs) == {"code_labs": {"clip": {"solved": True, "hints": 3,
                                                               "solution_asks": 0}}}
    # a hand lab drawn twice: the rows worked further win whole (cells belong to their rows)
    ours = {"hand_labs": {"h": {"seed": 1, "right": [], "row": 0}}}
    theirs = {"hand_labs": {"h": {"seed": 2, "right": [[0, "r"]], "row": 1}}}
    assert merge3({}, ours, theirs) == theirs


# --- fuzzing: any interleaving of two tutors' work and saves ------------------------------------
ACTIONS = st.lists(st.tuples(
    st.sampled_from(["a", "b"]),
    st.sampled_from(["sim", "task", "solve", "answer", "read", "save"]),
    st.integers(0, 3), st.integers(0, 2)), max_size=20)


@settings(max_examples=30, deadline=None)
@given(ACTIONS)
def test_fuzz_nothing_done_in_either_tutor_is_lost(tmp_path_factory, actions):
    path = tmp_path_factory.mktemp("merge") / "progress.json"
    tutors = {"a": Progress.load(path), "b": Progress.load(path)}
    done: set[tuple] = set()
    for who, action, chapter, item in actions:
        p = tutors[who]
        if action == "sim":
            p.try_sim(chapter, f"sim-{item}")
            done.add(("sim", chapter, f"sim-{item}"))
        elif action == "task":
            p.solve_lab(chapter, "lab", f"task-{item}")
            done.add(("task", chapter, f"task-{item}"))
        elif action == "solve":
            p.code_lab(f"lab-{item}").record_check(4, 4, True)
            done.add(("solve", f"lab-{item}"))
        elif action == "answer":
            p.answer(chapter, f"q-{item}", item, True)
        elif action == "read":
            p.mark_read(chapter)
            done.add(("read", chapter))
        else:
            p.save()
    tutors["a"].save()
    tutors["b"].save()
    final = Progress.load(path)
    for fact in done:
        if fact[0] == "sim":
            assert fact[2] in final.chapter(fact[1]).sims, fact
        elif fact[0] == "task":
            assert fact[2] in final.chapter(fact[1]).labs["lab"], fact
        elif fact[0] == "solve":
            assert final.code_labs[fact[1]].solved, fact
        else:
            assert final.chapter(fact[1]).read, fact
    assert final.to_dict() == tutors["b"].to_dict()  # the last to save holds what it wrote


def test_two_tutors_started_fresh_side_by_side_share_one_quiz_seed(tmp_path):
    path = tmp_path / "progress.json"
    a, b = Progress.load(path), Progress.load(path)  # neither found a file
    a.claim()
    b.claim()  # finds a's file and takes its seed before drawing a question
    assert b.quiz_seed == a.quiz_seed
    seed = a.quiz_seed
    b.try_sim(1, "cliff")
    b.save()
    a.answer(2, "q", 0, True)
    a.save()
    b.save()
    assert Progress.load(path).quiz_seed == a.quiz_seed == b.quiz_seed == seed
    assert Progress.load(path).chapter(1).sims == ["cliff"]
    loaded = Progress.load(path)
    loaded.claim()  # read from a file: nothing to claim, nothing rewritten
    assert loaded.quiz_seed == seed
