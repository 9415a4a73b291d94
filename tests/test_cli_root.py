"""The root command group: exit codes and one-line errors for every way a command can end."""

import sys

import typer
from typer.testing import CliRunner

from tutor.cli.main import InputError, TutorGroup


def make_app() -> typer.Typer:
    app = typer.Typer(cls=TutorGroup, add_completion=False)

    @app.command()
    def ok() -> None:
        print("fine")

    @app.command()
    def exit3() -> None:
        raise typer.Exit(3)

    @app.command()
    def sysexit4() -> None:
        sys.exit(4)

    @app.command()
    def interrupted() -> None:
        raise KeyboardInterrupt

    @app.command()
    def bad() -> None:
        raise InputError("--thing", "must be round")

    return app


def test_exit_codes_pass_through():
    runner, app = CliRunner(), make_app()
    assert runner.invoke(app, ["ok"]).exit_code == 0
    assert runner.invoke(app, ["exit3"]).exit_code == 3
    assert runner.invoke(app, ["sysexit4"]).exit_code == 4
    assert runner.invoke(app, ["interrupted"]).exit_code == 130


def test_input_error_is_one_line_with_exit_2():
    result = CliRunner().invoke(make_app(), ["bad"])
    assert result.exit_code == 2
    assert result.stderr == "tutor: error: --thing: must be round\n"
