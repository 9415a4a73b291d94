"""A lab's hint ladder, rung by rung, the same for ``tutor lab hint`` and the lab screen.

    1. the idea, in words
    2. the chapter's formula, in the lecture's notation
    3. one case worked by the calculator (lab.toml ``worked``: a line of ``tutor calc``)
    4. the solution, after asking twice (``--solution``; not a rung of this ladder)

Standard library only, but for rung 3, which runs the calculator (``calculators`` is standard
library too, loaded on first use).
"""

from __future__ import annotations

from tutor.labs.catalog import Lab


def rungs(lab: Lab) -> int:
    """How many rungs come before the solution."""
    return lab.ladder_length


def rung(lab: Lab, number: int) -> str:
    """Rung ``number`` (1-based) as text: the words, or the worked case with its command."""
    if number <= len(lab.hints):
        return lab.hints[number - 1]
    if number == len(lab.hints) + 1 and lab.worked:
        return worked_case(lab)
    raise IndexError(f"the {lab.name} lab has {rungs(lab)} hints")


def worked_case(lab: Lab) -> str:
    """The calculator's derivation of the lab's worked case, as plain text, under the command
    that prints it (so the learner can vary the numbers)."""
    from calculators.registry import calculator, parse_line

    name, args = parse_line(lab.worked)
    calc = calculator(name)
    derivation = calc.run(args)
    return (f"one case worked by the calculator ({calc.cli_example(lab.worked)}):\n\n"
            f"{derivation.to_plain()}")
