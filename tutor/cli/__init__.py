"""The commands: the Typer app behind `tutor` (``main``) and one module per command group.

Commands are thin: they parse the options, call the room that does the work (``tutor.runs``,
``tutor.labs``, ``tutor.render``, ``calculators``) and print what it returns.
"""
