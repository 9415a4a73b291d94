"""rl-tutor: learn, calculate and train advanced model-free RL in the terminal."""
__version__ = "0.1.0"
