"""Reusable Textual widgets: plots, sliders, simulations, code labs, quizzes, derivations."""
