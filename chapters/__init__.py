"""Lesson content: one Markdown file per chapter, quizzes as TOML, and the loader that resolves their numbers."""
