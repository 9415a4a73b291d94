"""The Textual UI: the app, its screens, its widgets and its one stylesheet."""
