"""`tutor calc ...`: the step-by-step calculators (being written)."""
import typer

app = typer.Typer(help="Work RL quantities line by line.", no_args_is_help=True)
