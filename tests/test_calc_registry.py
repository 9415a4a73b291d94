"""One calculator registry, three front ends: every input of every calculator reaches the
calculation from `tutor calc`, from a chapter reference and from the TUI's calculator screen,
and the three give the same Derivation."""

import io
import json
import math

import pytest
from textual.app import App
from typer.testing import CliRunner

from calculators.checks import CalcInputError
from calculators.registry import CALCULATORS, FLAG, parse_line
from chapters.loader import ChapterError, compute, render_text
from tutor.cli.main import app as cli_app
from tutor.tui.screens.calculator import CalculatorScreen

runner = CliRunner()


def _kl(p, q):
    return sum(pi * math.log(pi / qi) for pi, qi in zip(p, q, strict=True))


def _softmax(z):
    e = [math.exp(x) for x in z]
    return [x / sum(e) for x in e]


def _h(p):
    return -sum(x * math.log(x) for x in p)


def _gauss_kl(m1, s1, m2, s2):
    return math.log(s2 / s1) + (s1 ** 2 + (m1 - m2) ** 2) / (2 * s2 ** 2) - 0.5


# (line in the chapters' syntax, the same as `tutor calc` arguments, the result worked by hand)
CASES = [
    ("ratio new=0.9 old=0.5 eps=0.1", ["ratio", "--new", "0.9", "--old", "0.5", "--eps", "0.1"], 1.8),
    ("ratio logp_new=-0.5 logp_old=-1.5",
     ["ratio", "--logp-new", "-0.5", "--logp-old", "-1.5"], math.e),
    ("clip r=1.5 adv=-2 eps=0.3", ["clip", "--r", "1.5", "--adv", "-2", "--eps", "0.3"], -3.0),
    # a sweep: with A > 0, L is flat above 1+ε = 1.25
    ("clip r=0.7,1.0,1.4 adv=1 eps=0.25",
     ["clip", "--r", "0.7,1.0,1.4", "--adv", "1", "--eps", "0.25"], [1.4]),
    ("kl p=1,1 q=9,1 normalize bits", ["kl", "--p", "1,1", "--q", "9,1", "--normalize", "--bits"],
     _kl([0.5, 0.5], [0.9, 0.1]) / math.log(2)),
    ("kl logits_p=0,0 logits_q=2,0 temperature=2",
     ["kl", "--logits-p", "0,0", "--logits-q", "2,0", "--temperature", "2"],
     _kl([0.5, 0.5], _softmax([1.0, 0.0]))),
    ('kl gaussian="0,1 1,2"', ["kl", "--gaussian", "0,1", "1,2"], _gauss_kl(0, 1, 1, 2)),
    ('kl gaussian="0,0;1,1 1,0;2,1" bits', ["kl", "--gaussian", "0,0;1,1", "1,0;2,1", "--bits"],
     (_gauss_kl(0, 1, 1, 2) + _gauss_kl(0, 1, 0, 1)) / math.log(2)),
    ("entropy p=2,1,1 normalize bits alpha=0.5",
     ["entropy", "--p", "2,1,1", "--normalize", "--bits", "--alpha", "0.5"], 1.5),
    ("entropy logits=1,2,3 temperature=2", ["entropy", "--logits", "1,2,3", "--temperature", "2"],
     _h(_softmax([0.5, 1.0, 1.5]))),
    ("entropy gaussian=0.5,1 mu=0.3,0 alpha=0.1",
     ["entropy", "--gaussian", "0.5,1", "--mu", "0.3,0", "--alpha", "0.1"],
     0.5 * math.log(2 * math.pi * math.e * 0.25) + 0.5 * math.log(2 * math.pi * math.e)),
    # δ = (1 + 0.9·0.4 − 0.5, 0 + 0.9·0.3 − 0.4, 1 + 0.9·2 − 0.3) = (0.86, −0.13, 2.5), γλ = 0.45
    ("returns rewards=1,0,1 values=0.5,0.4,0.3 gamma=0.9 lam=0.5 last_value=2",
     ["returns", "--rewards", "1,0,1", "--values", "0.5,0.4,0.3", "--gamma", "0.9", "--lam", "0.5",
      "--last-value", "2"], [0.86 + 0.45 * (-0.13 + 0.45 * 2.5), -0.13 + 0.45 * 2.5, 2.5]),
    ("npg fisher=4,0;0,0.5 grad=1,1 delta=0.02 alpha=0.2",
     ["npg", "--fisher", "4,0;0,0.5", "--grad", "1,1", "--delta", "0.02", "--alpha", "0.2"],
     [0.25, 2.0]),
    ("td3-target r=1 gamma=0.9 q1=10 q2=9", ["td3-target", "--r", "1", "--gamma", "0.9", "--q1",
                                            "10", "--q2", "9"], 1 + 0.9 * 9),
    # noise 0.3·3 = 0.9 is clipped to 0.4, 0.9 + 0.4 to the top 1.2; done: the target is r
    ("td3-target r=1 q1=10 q2=9 mu_next=0.9 noise=0.3 z=3 noise_clip=0.4 low=-2 high=1.2 done",
     ["td3-target", "--r", "1", "--q1", "10", "--q2", "9", "--mu-next", "0.9", "--noise", "0.3",
      "--z", "3", "--noise-clip", "0.4", "--low", "-2", "--high", "1.2", "--done"], 1.0),
    ("sac-target r=1 gamma=0.9 q1=12 q2=10 alpha=0.2 logp=-1.5 done=false",
     ["sac-target", "--r", "1", "--gamma", "0.9", "--q1", "12", "--q2", "10", "--alpha", "0.2",
      "--logp", "-1.5"], 1 + 0.9 * (10 + 0.2 * 1.5)),
    ("sac-target r=1 q1=12 q2=10 alpha=0.2 logp=-1.5 done",
     ["sac-target", "--r", "1", "--q1", "12", "--q2", "10", "--alpha", "0.2", "--logp", "-1.5",
      "--done"], 1.0),
    # −min(0.9·(−1), 0.9·(−1)) + 0.4·½(0.5 − 1)² − 0.1·1.2, with ε = 0.3 the ratio is inside
    ("ppo-loss r=0.9 adv=-1 value=0.5 ret=1 eps=0.3 entropy=1.2 vf_coef=0.4 ent_coef=0.1",
     ["ppo-loss", "--r", "0.9", "--adv", "-1", "--value", "0.5", "--ret", "1", "--eps", "0.3",
      "--entropy", "1.2", "--vf-coef", "0.4", "--ent-coef", "0.1"], 0.9 + 0.4 * 0.125 - 0.12),
    ("ratios r=0.5,1,2 eps=0.1 target_kl=0.01",
     ["ratios", "--r", "0.5,1,2", "--eps", "0.1", "--target-kl", "0.01"],
     ((0.5 - 1 - math.log(0.5)) + (2 - 1 - math.log(2))) / 3),
    # log N(1; 0.2, 2²) − ln(1 − tanh² 1)
    ("squash u=1 mu=0.2 sigma=2", ["squash", "--u", "1", "--mu", "0.2", "--sigma", "2"],
     -0.08 - math.log(2) - 0.5 * math.log(2 * math.pi) - math.log(1 - math.tanh(1) ** 2)),
    # log α ← ln 0.5 − 0.2·(−(−2 + 3)) with H̄ = −3 given; and with dim = 2: ln 0.5 − 0.2·(−(−1 − 2))
    ("sac-alpha alpha=0.5 logp=-2 target=3 lr=0.2",
     ["sac-alpha", "--alpha", "0.5", "--logp", "-2", "--target", "3", "--lr", "0.2"],
     0.5 * math.exp(0.2)),
    ("sac-alpha alpha=0.5 logp=-1 dim=2", ["sac-alpha", "--alpha", "0.5", "--logp", "-1", "--dim", "2"],
     0.5 * math.exp(-0.01 * 3)),
    # the code labs' calculators: F⁻¹g = (3, −1; −1, 4)·g / 11, reached in n = 2 iterations
    ("cg fisher=4,1;1,3 grad=1,-2 iters=2",
     ["cg", "--fisher", "4,1;1,3", "--grad", "1,-2", "--iters", "2"], [5 / 11, -9 / 11]),
    # the full step's KL 0.02·(1 + 0.5) = 0.03 > δ = 0.025; 0.8 of it: 0.64·0.02·1.4 = 0.01792,
    # with a gain 0.08 − ½·0.64·0.05 > 0: taken
    ("line-search slope=0.1 curvature=0.05 kl=0.02 delta=0.025 growth=0.5 shrink=0.8 "
     "backtracks=5", ["line-search", "--slope", "0.1", "--curvature", "0.05", "--kl", "0.02",
                      "--delta", "0.025", "--growth", "0.5", "--shrink", "0.8",
                      "--backtracks", "5"], 0.8),
    # r = (e^0.5, 1) and A = (1, −1) as given: the first ratio is clipped to 1.3, so
    # −mean L_CLIP = −(1.3 − 1)/2; ½ mean (V − R̂)² = 0.25; mean H = 0.5
    ("ppo-batch logp_new=0.5,0 logp_old=0,0 adv=1,-1 value=1,0 ret=0,0 entropy=0.5,0.5 eps=0.3 "
     "vf_coef=0.4 ent_coef=0.1 raw",
     ["ppo-batch", "--logp-new", "0.5,0", "--logp-old", "0,0", "--adv", "1,-1", "--value", "1,0",
      "--ret", "0,0", "--entropy", "0.5,0.5", "--eps", "0.3", "--vf-coef", "0.4", "--ent-coef",
      "0.1", "--raw"], -0.15 + 0.4 * 0.25 - 0.1 * 0.5),
    # Ĝ1 = 1 + 0.5·2, Ĝ0 = 1 (the episode ends after step 0): Â = (0.5, 2), −mean(−0.5, −4)
    ("pg-loss rewards=1,1 logp=-1,-2 dones=1,0 values=0.5,0 gamma=0.5 last_value=2",
     ["pg-loss", "--rewards", "1,1", "--logp", "-1,-2", "--dones", "1,0", "--values", "0.5,0",
      "--gamma", "0.5", "--last-value", "2"], 2.25),
    # done: y = r = 1, so (3 − 1)² + (4 − 1)²
    ("twin-td r=1 q1=3 q2=4 q1_next=5 q2_next=6 gamma=0.5 done",
     ["twin-td", "--r", "1", "--q1", "3", "--q2", "4", "--q1-next", "5", "--q2-next", "6",
      "--gamma", "0.5", "--done"], 13.0),
    ("polyak target=1,2 online=3,6 tau=0.25",
     ["polyak", "--target", "1,2", "--online", "3,6", "--tau", "0.25"], [1.5, 3.0]),
    # (action-grad stays last: the TUI test lists the inputs of the last line's calculator)
    ("action-grad action=0.2,-0.1 target=0.5,0.3 curvature=1,2 c=1 lr=0.5",
     ["action-grad", "--action", "0.2,-0.1", "--target", "0.5,0.3", "--curvature", "1,2", "--c",
      "1", "--lr", "0.5"], [0.3, 0.8]),
]
IDS = [line.split()[0] + "-" + str(i) for i, (line, _, _) in enumerate(CASES)]


def chapter(line):
    name, args = parse_line(line)
    return compute(name, args)


def cli(argv, mode="--json"):
    result = runner.invoke(cli_app, ["calc", *argv, mode])
    assert result.exit_code == 0, result.output
    return result.stdout


def test_the_cases_give_every_input_of_every_calculator():
    used = {name: set() for name in CALCULATORS}
    for line, argv, _ in CASES:
        name, args = parse_line(line)
        assert argv[0] == name
        used[name] |= set(args)
    for name, calc in CALCULATORS.items():
        assert used[name] == {item.name for item in calc.inputs}, name


@pytest.mark.parametrize(("line", "argv", "expected"), CASES, ids=IDS)
def test_chapter_and_cli_give_the_same_derivation(line, argv, expected):
    d = chapter(line)
    assert d.value() == pytest.approx(expected, abs=1e-4)
    assert json.loads(cli(argv)) == d.to_dict()
    assert cli(argv, "--plain") == d.to_plain() + "\n"
    # a {{ }} reference shows the same result
    assert render_text("{{ " + line + " }}") == d.result.display


@pytest.mark.parametrize(("line", "argv", "expected"), CASES, ids=IDS)
def test_every_given_input_reaches_the_calculation(line, argv, expected):
    name, args = parse_line(line)
    calc = CALCULATORS[name]
    full = calc.run(args)
    for key, text in args.items():
        if calc.input(key).kind is FLAG and text == "false":
            continue  # the default, written out
        rest = {k: v for k, v in args.items() if k != key}
        try:
            without = calc.run(rest)
        except CalcInputError:
            continue  # the calculation cannot go without it
        assert without != full, f"{line}: {key} made no difference"


def test_td3_smoothing_reaches_the_target_action():
    d = chapter(CASES[14][0])
    assert d.value("noise") == pytest.approx(0.9)
    assert d.value("clipped_noise") == pytest.approx(0.4)
    assert d.value("target_action") == pytest.approx(1.2)
    assert d.inputs["low"] == -2 and d.inputs["high"] == 1.2


def test_help_lists_every_input_with_its_default():
    for name, calc in CALCULATORS.items():
        result = runner.invoke(cli_app, ["calc", name, "--help"], terminal_width=200)
        assert result.exit_code == 0
        for item in calc.inputs:
            assert item.flag in result.stdout, (name, item.flag)
            if item.default_text():
                assert f"[default: {item.default_text()}]" in result.stdout, (name, item.name)


def test_every_example_runs_on_every_front_end():
    for calc in CALCULATORS.values():
        for line in calc.examples:
            argv = calc.cli_example(line).split()[2:]
            argv = [w.strip('"') for w in argv]
            assert json.loads(cli(argv)) == chapter(line).to_dict()


# (line, command-line arguments or None where the CLI itself refuses first, the input named,
#  and words the one-line message must contain)
BAD = [
    ("clip r=1.5 adv=two", ["clip", "--r", "1.5", "--adv", "two"], "adv", "expected a number"),
    ("npg fisher=2,0;0,x grad=1,1", ["npg", "--fisher", "2,0;0,x", "--grad", "1,1"], "fisher",
     "expected a number"),
    ("td3-target r=1 q1=1 q2=1 done=maybe", None, "done", "true or false"),
    ("kl gaussian=0,1", None, "gaussian", "two Gaussians"),
    ("td3-target r=1 q1=1 q2=1 z=1", ["td3-target", "--r", "1", "--q1", "1", "--q2", "1", "--z",
                                      "1"], "z", "mu-next"),
    ("entropy gaussian=1 bits", ["entropy", "--gaussian", "1", "--bits"], "gaussian", "bits"),
    ("entropy p=0.5,0.5 mu=1", ["entropy", "--p", "0.5,0.5", "--mu", "1"], "mu", "gaussian"),
    ("kl p=0.5,0.5 q=0.5,0.5 temperature=2", ["kl", "--p", "0.5,0.5", "--q", "0.5,0.5",
                                              "--temperature", "2"], "temperature", "logits-p"),
    ("kl gaussian=\"0,1 1,2\" p=0.5,0.5", ["kl", "--gaussian", "0,1", "1,2", "--p", "0.5,0.5"],
     "gaussian", "--p"),
    ("clip r=1.5 adv=2 epsilon=0.1", None, "epsilon", "its inputs: r, adv, eps"),
    ("clip r=1.5", None, "adv", "required"),
]


@pytest.mark.parametrize(("line", "argv", "param", "words"), BAD)
def test_a_bad_input_is_named_on_the_cli_and_in_a_chapter(line, argv, param, words):
    name, args = parse_line(line)
    with pytest.raises(CalcInputError) as caught:
        CALCULATORS[name].run(args)
    assert caught.value.param == param and words in caught.value.rule
    with pytest.raises(ChapterError, match=param):
        render_text("{{ " + line + " }}")
    if argv is not None:
        result = runner.invoke(cli_app, ["calc", *argv])
        assert result.exit_code == 2 and result.stdout == ""
        assert result.stderr.startswith(f"tutor: error: --{param.replace('_', '-')}: ")
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1


# --- the TUI screen, driven as a learner drives it ------------------------------------------------


class _Host(App):
    """The calculator screen alone, as the tutor pushes it."""

    def on_mount(self) -> None:
        self.push_screen(CalculatorScreen("clip"))

    def action_go_home(self) -> None:
        pass


async def _submit(pilot, line):
    field = pilot.app.screen.query_one("#calc-input")
    field.value = line
    await pilot.press("enter")
    await pilot.pause()
    return pilot.app.screen


def _shown_text(screen):
    from rich.console import Console

    console = Console(width=120, file=io.StringIO())
    console.print(screen.query_one("#calc-result").content)
    return console.file.getvalue()


async def test_the_tui_screen_gives_the_same_derivation_for_every_case():
    async with _Host().run_test(size=(100, 40)) as pilot:
        await pilot.pause()
        screen = pilot.app.screen
        # type one line key by key, as a learner would
        screen.query_one("#calc-input").value = ""
        await pilot.press(*"ratio new=0.9 old=0.5", "enter")
        await pilot.pause()
        assert screen.derivation.value() == pytest.approx(1.8)
        assert "result: probability ratio = 1.8" in _shown_text(screen)
        for line, _, _ in CASES:
            screen = await _submit(pilot, line)
            expected = chapter(line)
            assert screen.derivation == expected, line
            assert screen.query_one("#calc-result").content.derivation == expected  # as Worked
            shown = _shown_text(screen)
            assert f"result: {expected.result.label} = {expected.result.display}" in shown
        # the inputs of the calculator on the line are listed, every one of them
        listing = str(screen.query_one("#calc-inputs").content)
        assert all(f"  {item.name} " in listing for item in CALCULATORS["action-grad"].inputs)
        for line, _, param, _ in BAD:
            screen = await _submit(pilot, line)
            assert screen.derivation is None
            message = _shown_text(screen)
            assert message.startswith("Can't compute: ") and param in message and "--" not in message


async def test_the_calculator_line_keeps_the_focus_yet_f1_helps_and_pages_scroll(tmp_path):
    # '?' is text on the calculator's line: F1 opens the help, PageDown/PageUp scroll the
    # derivation while the line keeps the focus; and the runs browser's help lists its Enter
    from tutor.tui.app import TutorApp
    from tutor.tui.screens.help import HelpScreen, screen_keys

    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("c")
        await pilot.pause()
        calc = app.screen
        assert isinstance(calc, CalculatorScreen)
        await pilot.press("question_mark")
        assert calc.query_one("#calc-input").value.endswith("?")
        await pilot.press("f1")
        await pilot.pause()
        assert isinstance(app.screen, HelpScreen)
        await pilot.press("f1")
        await pilot.pause()
        assert app.screen is calc
        output = calc.query_one("#calc-output")
        assert output.max_scroll_y > 0 and output.scroll_y == 0
        await pilot.press("pagedown")
        await pilot.pause()
        assert output.scroll_y > 0 and calc.query_one("#calc-input").has_focus
        await pilot.press("pageup")
        await pilot.pause()
        assert output.scroll_y == 0
        await pilot.press("escape")
        await pilot.press("r")
        await pilot.pause()
        assert any("open the run" in does for _, does in screen_keys(app.screen))
