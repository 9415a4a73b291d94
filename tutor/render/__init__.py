"""Pictures and tables that the CLI and the TUI both draw: the braille canvas, charts, figures
and a run's probes as the chapters' tables. No Textual here."""
