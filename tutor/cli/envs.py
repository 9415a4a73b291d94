"""`tutor envs ...`: list the pymunk mini envs, or watch one play in the terminal.

Keep this module light: `tutor calc` imports it through `tutor.cli.main`, so gymnasium, pymunk and
mini_envs are imported inside the commands only.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import typer

from tutor.cli.options import ascii_float, ascii_int

app = typer.Typer(
    help="The mini physics envs (pymunk, Gymnasium API): list them or watch one play.",
    invoke_without_command=True,
    no_args_is_help=False,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

POLICIES = ("random", "zero")
#: a seed Gymnasium's reset takes: a whole number in [0, 2³² − 1] once the episode index is added
MAX_SEED = 2**32 - 1
MAX_EPISODES = 100_000


def _names() -> dict[str, str]:
    """Short name -> Gymnasium id, from the one list of our envs (``mini_envs.catalog``)."""
    from mini_envs.catalog import SHORT_NAMES

    return SHORT_NAMES


def _input_error(option: str, rule: str) -> Exception:
    from tutor.cli.errors import InputError

    return InputError(option, rule)


def _describe_space(space: Any) -> str:
    """`Discrete(2)` or `Box(-1, 1, (2,))`-style text that stays one short line."""
    import numpy as np
    from gymnasium import spaces

    if isinstance(space, spaces.Discrete):
        return f"Discrete({space.n})"
    if isinstance(space, spaces.Box):
        if np.all(space.low == space.low.flat[0]) and np.all(space.high == space.high.flat[0]):
            return f"Box({space.low.flat[0]:g}, {space.high.flat[0]:g}, {space.shape}) {space.dtype}"
        return f"Box{space.shape} {space.dtype}, finite bounds"
    return str(space)


@app.callback()
def envs(ctx: typer.Context) -> None:
    """With no command, list the envs with their spaces."""
    if ctx.invoked_subcommand is not None:
        return
    import gymnasium as gym

    import mini_envs

    mini_envs.register()

    import textwrap

    from mini_envs.catalog import goal_of

    # every line fits 80 columns
    typer.echo("Mini envs on pymunk physics, behind Gymnasium's API. In Python:")
    typer.echo("  import mini_envs; mini_envs.register(); gymnasium.make(ID)")
    for name, env_id in _names().items():
        env = gym.make(env_id)
        spec = env.spec
        doc = (type(env.unwrapped).__doc__ or "").strip().splitlines()[0]
        limit = f"{spec.max_episode_steps} steps"
        goal = goal_of(env_id)
        if goal is not None:
            limit += f", solved at {goal.describe()}"
        typer.echo("")
        typer.echo(f"  {name:<21}{env_id}")
        typer.echo(textwrap.fill(doc, width=80, initial_indent="    ", subsequent_indent="    "))
        typer.echo(f"    actions       {_describe_space(env.action_space)}")
        typer.echo(f"    observations  {_describe_space(env.observation_space)}")
        typer.echo(f"    episodes      {limit}")
        env.close()
    typer.echo("")
    typer.echo("Watch one: tutor envs show cartpole [--policy random|zero] [--episodes N]")
    typer.echo("           [--no-animate]")


def _is_terminal() -> bool:
    return sys.stdout.isatty()


class _Screen:
    """Redraws a text frame in place on a terminal (cursor up, overwrite, clear to end of line)."""

    def __init__(self) -> None:
        self._height = 0

    def draw(self, frame: str) -> None:
        lines = frame.split("\n")
        out = [f"\x1b[{self._height}F"] if self._height else ["\x1b[?25l"]  # hide the cursor
        out += [line + "\x1b[K\n" for line in lines]
        sys.stdout.write("".join(out))
        sys.stdout.flush()
        self._height = len(lines)

    def keep(self) -> None:
        """Leave the current frame on screen; the next one is drawn below it."""
        self._height = 0

    def close(self) -> None:
        sys.stdout.write("\x1b[?25h")  # show the cursor again
        sys.stdout.flush()


def _episode_line(index: int, name: str, total: float, steps: int, terminated: bool, info: dict) -> str:
    if not terminated:
        ending = "time limit"
    elif name.startswith("cartpole"):
        ending = "terminated: the pole passed 12° or the cart passed 2.4 m"
    else:
        ending = "terminated"
    line = f"episode {index}: return {total:.2f} over {steps} steps ({ending})"
    if "distance" in info:
        line += f", final distance {info['distance']:.3f} m" + (" (on target)" if info["is_success"] else "")
    return line


@app.command()
def show(
    env_name: str = typer.Argument(..., metavar="ENV", help="cartpole, cartpole-continuous or reacher, or its id."),
    policy: str = typer.Option(
        "random",
        "--policy",
        help="random: uniform actions. zero: no force (the discrete cart-pole, which has no zero "
        "action, alternates left and right pushes).",
    ),
    episodes: int = typer.Option(1, "--episodes", click_type=ascii_int(), help="How many episodes to play."),
    seed: int = typer.Option(0, "--seed", click_type=ascii_int(), help="Seed of the first episode (episode k uses seed + k)."),
    fps: float = typer.Option(None, "--fps", click_type=ascii_float(), help="Frames per second (default: the env's own, 50)."),
    animate: bool = typer.Option(
        True, "--animate/--no-animate", help="Draw the frames (on a terminal), or print only the returns."
    ),
) -> None:
    """Play ENV in the terminal with ansi frames and print each episode's return. Ctrl-C stops."""
    import math

    from mini_envs.catalog import closest, resolve

    names = _names()
    env_id = resolve(env_name)  # a short name, in any case, or one of our ids as it is
    if env_id not in names.values():
        near = closest(env_name)
        hint = f"; did you mean {near}?" if near in names.values() else ""
        raise _input_error("ENV", f"must be one of {', '.join(names)} or their ids "
                           f"(got {env_name!r}){hint}")
    name = next(short for short, known in names.items() if known == env_id)
    if policy not in POLICIES:
        raise _input_error("--policy", f"must be one of {', '.join(POLICIES)}")
    if not 1 <= episodes <= MAX_EPISODES:
        raise _input_error("--episodes", f"must be in [1, {MAX_EPISODES:,}] (got {episodes})")
    if not 0 <= seed <= MAX_SEED - episodes:
        raise _input_error("--seed", f"must be a whole number in [0, {MAX_SEED - episodes:,}] "
                           f"(got {seed})")
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise _input_error("--fps", f"must be a finite positive number of frames per second "
                           f"(got {fps})")

    import gymnasium as gym
    import numpy as np

    import mini_envs

    mini_envs.register()

    env = gym.make(env_id, render_mode="ansi")
    delay = 1.0 / (fps or env.metadata["render_fps"])
    live = animate and _is_terminal()
    screen = _Screen() if live else None
    env.action_space.seed(seed)
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    zero = np.zeros(env.action_space.shape, dtype=np.float32) if not discrete else None
    from algorithms.common.episodes import play_episode

    def act(_obs):
        if screen is not None:
            time.sleep(delay)  # the frame on screen stays for its time before the next step
        if policy == "random":
            return env.action_space.sample()
        return steps % 2 if discrete else zero

    returns: list[float] = []
    index, total, steps = 1, 0.0, 0
    try:
        for index in range(1, episodes + 1):
            total, steps = 0.0, 0
            if screen is not None:
                env.reset(seed=seed + index - 1)  # the first frame, before the first step
                screen.draw(env.render())
            for step in play_episode(env, act, seed + index - 1):
                total, steps = step.episode_return, step.t
                if screen is not None:
                    screen.draw(env.render())
            if screen is None and animate:
                typer.echo(env.render())
            returns.append(total)
            typer.echo(_episode_line(index, name, total, steps, step.terminated, step.info))
            if screen is not None:
                screen.keep()  # the episode line sits under its last frame; redraw below both
    except KeyboardInterrupt:
        typer.echo("")
        typer.echo(f"stopped in episode {index} after {steps} steps, return so far {total:.2f}")
        sys.stderr.write("tutor: error: interrupted by Ctrl-C\n")
        raise typer.Exit(130) from None  # the shell's code for SIGINT (128 + 2)
    finally:
        if screen is not None:
            screen.close()
        env.close()
    if episodes > 1:
        typer.echo(f"mean return over {episodes} episodes: {sum(returns) / len(returns):.2f}")
