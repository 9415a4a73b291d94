"""What `tutor` with no command does."""


def run_default() -> None:
    print("rl-tutor: try `tutor calc --help`.")
