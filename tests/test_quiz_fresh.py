"""A question with fresh numbers driven with keys: a wrong answer, r for new numbers, the right
answer, and the score, the numbers and the answer still there after a restart."""

import json

from chapters.loader import load_chapters
from tutor.tui.app import TutorApp
from tutor.tui.widgets.quiz import Quiz, QuizQuestion

CHAPTER = 5


def plain(widget) -> str:
    import io

    from rich.console import Console

    console = Console(width=76, file=io.StringIO(), color_system=None)
    console.print(widget.render())
    return " ".join(console.file.getvalue().split())


def fresh_widget(app) -> QuizQuestion:
    return next(w for w in app.screen.query(QuizQuestion) if w.fresh is not None)


async def test_a_fresh_question_wrong_then_right_and_the_score_survives_a_restart(tmp_path):
    path = tmp_path / "state" / "progress.json"
    fresh = load_chapters()[CHAPTER].fresh[0]
    app = TutorApp(start_chapter=CHAPTER, progress_path=path)
    app.progress.quiz_seed = 4242
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        widget = fresh_widget(app)
        first = fresh.draw(4242, 0)
        assert widget.question == first  # the seed and attempt 0 decide the numbers
        widget.focus()
        await pilot.pause()
        wrong = (first.correct + 1) % len(first.options)
        await pilot.press(str(wrong + 1))
        await pilot.pause()
        saved = app.progress.chapter(CHAPTER)
        assert saved.quiz[fresh.id] == wrong and saved.quiz_correct[fresh.id] is False
        shown = plain(widget)
        # the pick is explained by the mistake it matches, and the right option by its working
        mistake = first.options[wrong].why.partition(":")[0]
        assert mistake in shown and "Right:" in shown and "r for new numbers" in shown
        await pilot.press("r")  # a new attempt: new numbers
        await pilot.pause()
        second = fresh.draw(4242, 1)
        assert widget.question == second and second.prompt != first.prompt
        assert fresh.id not in saved.quiz and saved.attempts[fresh.id] == 1
        await pilot.press(str(second.correct + 1))
        await pilot.pause()
        assert saved.quiz_correct[fresh.id] is True
        right_before = app.screen.query_one(Quiz).score()[0]
        assert right_before >= 1
    data = json.loads(path.read_text())
    assert data["quiz_seed"] == 4242
    assert data["chapters"][str(CHAPTER)]["attempts"][fresh.id] == 1
    assert data["chapters"][str(CHAPTER)]["quiz"][fresh.id] == second.correct

    again = TutorApp(start_chapter=CHAPTER, progress_path=path)
    assert again.progress.quiz_seed == 4242
    async with again.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        widget = fresh_widget(again)
        assert widget.question == second and widget.attempt == 1
        assert widget.chosen == second.correct
        assert again.screen.query_one(Quiz).score()[0] == right_before
        score = str(again.screen.query_one(Quiz).query_one("#score").render())
        assert f"Score: {right_before}/{load_chapters()[CHAPTER].question_count}" in score
