"""What `tutor` with no command does: open the Learn mode, or say what exists if it can't."""

from __future__ import annotations

import sys

WELCOME = """\
rl-tutor: advanced model-free RL (NPG, TRPO, PPO, DDPG, TD3, SAC) in the terminal.

  tutor calc ratio   --new 0.99 --old 0.05        importance ratio against the clip band
  tutor calc clip    --r 1.5 --adv 2 --plot       PPO's clipped objective, or a sweep table
  tutor calc kl      --p 0.5,0.5 --q 0.9,0.1      KL both ways, term by term
  tutor calc entropy --p 0.9,0.05,0.05 --alpha 0.2
  tutor calc returns --rewards 1,0,1 --values 0.5,0.4,0.3
  tutor calc npg     --fisher "4,0;0,0.5" --grad 1,1
  tutor calc td3-target / sac-target / action-grad / ppo-loss / ratios / squash / sac-alpha

Every command has --help with an example; --plain and --json change the output.
"""


def run_default() -> None:
    """Open the tutor if the Learn mode is installed and stdout is a terminal, else print help."""
    try:
        from tutor.tui.app import run_app  # the Textual app (Learn mode)
    except ImportError:
        run_app = None
    if run_app is not None and sys.stdout.isatty():
        run_app()
        return
    sys.stdout.write(WELCOME)
