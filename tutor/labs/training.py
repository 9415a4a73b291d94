"""Train with your code: a lab's functions in place of the library's, beside a run of the library's.

``specs(lab)`` gives two RunSpecs with the same algorithm, env, Config and seed: the library's run
and the learner's, which names the learner's file (``RunSpec.lab``, ``RunSpec.lab_file``). The
worker process of the learner's run calls ``install`` before training (``RunSpec.setup``, the
worker's hook): it loads the file and rebinds the algorithm module's global (``algorithms.ppo.clipped_surrogate``, ``algorithms.ppo.gae``,
``algorithms.td3.td3_target`` and ``smoothed_target_action``) to an adapter that calls the
learner's function with ``xp = jax.numpy``. The update looks those names up when it is traced,
so the jitted update traces the learner's function; nothing in ``algorithms/`` changes.

Matching curves are the final check: ``compare`` reads the two runs back and says whether every
episode return agrees.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tutor.labs.catalog import Lab


def load_module(path: Path | str, name: str = "learner_lab") -> types.ModuleType:
    """The learner's file as a module (its top level runs here: call it after the checks)."""
    path = Path(path)
    module = types.ModuleType(name)
    module.__file__ = str(path)
    code = compile(path.read_text(encoding="utf-8"), str(path), "exec")
    exec(code, module.__dict__)  # noqa: S102 - the learner's file, checked before training
    return module


def adapters(lab_name: str, module: types.ModuleType) -> dict[tuple[str, str], Callable]:
    """(algorithm module, global name) → the function to put there, calling the learner's."""
    import jax.numpy as jnp
    import numpy as np

    if lab_name == "clip":
        learner = module.clipped_surrogate

        def clipped_surrogate(ratio, advantage, eps):
            return learner(jnp, r=ratio, A=advantage, eps=eps)

        return {("algorithms.ppo", "clipped_surrogate"): clipped_surrogate}
    if lab_name == "gae":
        learner = module.gae

        def gae(rewards, values, dones, last_value, gamma, lam):
            # the rollout already added γ·V(final obs) to a time-limit cut's reward and marks it
            # done, so for the library's arguments a cut is a termination with that reward
            next_values = jnp.concatenate([values[1:], last_value[None]], axis=0)
            terminated = dones.astype(jnp.float32)
            return learner(jnp, rewards=rewards, values=values, next_values=next_values,
                           terminated=terminated, truncated=jnp.zeros_like(terminated),
                           gamma=gamma, lam=lam)

        return {("algorithms.ppo", "gae"): gae}
    if lab_name == "td3-target":
        target, smoothing = module.td3_target, module.smoothed_target_action

        def td3_target(reward, discount, done, q1_next, q2_next=None, twin_critics=True):
            q2 = q2_next if twin_critics else q1_next  # min(Q1′, Q1′) = Q1′: DDPG's target
            return target(jnp, r=reward, gamma=discount, done=done, q1=q1_next, q2=q2)

        def smoothed_target_action(target_action, z, noise, noise_clip, scale, low, high):
            # the library scales the clipped noise by the Box's half-width; on a [-1, 1] box
            # that is 1, and clip(σz, −c, c)·s = clip(sσz, −sc, sc) elsewhere
            s = np.asarray(scale)
            sigma, c = (noise, noise_clip) if np.all(s == 1) else (noise * s, noise_clip * s)
            return smoothing(jnp, mu_next=target_action, z=z, sigma=sigma, c=c, low=low, high=high)

        return {("algorithms.td3", "td3_target"): td3_target,
                ("algorithms.td3", "smoothed_target_action"): smoothed_target_action}
    raise KeyError(f"the {lab_name} lab does not train an agent")


def install(lab_name: str, path: Path | str) -> list[str]:
    """Put the learner's functions in place of the library's in this process; returns what was
    replaced (``algorithms.ppo.clipped_surrogate``, ...)."""
    import importlib

    replaced = []
    for (module_name, name), function in adapters(lab_name, load_module(path)).items():
        target = importlib.import_module(module_name)
        if not callable(getattr(target, name, None)):
            raise AttributeError(f"{module_name} has no function {name} to replace")
        setattr(target, name, function)
        replaced.append(f"{module_name}.{name}")
    return replaced


def install_for_run(spec: Any) -> None:
    """The worker's setup hook for a learner's run (``RunSpec.setup``): ``install`` the spec's lab
    file, or raise with the reason in words."""
    try:
        install(spec.lab, spec.lab_file)
    except Exception as exc:  # the learner's file: anything can happen at its top level
        raise RuntimeError(f"your {spec.lab} lab file could not be put in place: "
                           f"{type(exc).__name__}: {exc}") from exc


def env_of(lab: Lab) -> str:
    """The env a lab's runs train on: its algorithm family's usual cart-pole."""
    from algorithms.interface import family_of
    from mini_envs.catalog import default_env

    return default_env(family_of(lab.trains))


def specs(lab: Lab, path: Path, steps: int | None = None, seed: int = 0) -> list:
    """[the library's run, the learner's run]: the same algorithm, env, Config and seed."""
    from algorithms.config import parse_config
    from algorithms.rundir import new_run_dir
    from tutor.runs.spec import RunSpec

    config = parse_config(lab.trains, [], steps=steps, seed=seed)
    env = env_of(lab)
    library = RunSpec(lab.trains, env, config, out=str(new_run_dir(lab.trains)),
                      label=f"{lab.trains} library s{seed}", experiment=f"lab-{lab.name}")
    yours = RunSpec(lab.trains, env, config, out=str(new_run_dir(lab.trains)),
                    label=f"{lab.trains} your {lab.name} s{seed}", experiment=f"lab-{lab.name}",
                    lab=lab.name, lab_file=str(path), setup="tutor.labs.training:install_for_run")
    return [library, yours]


@dataclass(frozen=True)
class Comparison:
    """Whether two runs' episode returns agree, episode by episode."""

    episodes: int  # compared (the shorter run's count)
    first_difference: int | None  # index of the first episode whose return differs
    goal_steps: tuple[int | None, int | None]
    text: str

    @property
    def equal(self) -> bool:
        return self.episodes > 0 and self.first_difference is None


def compare(library: Any, yours: Any) -> Comparison:
    """Compare two runs (their ``RunHistory``): the library's first, the learner's second."""
    a, b = list(library.returns.ys), list(yours.returns.ys)
    n = min(len(a), len(b))
    first = next((i for i in range(n) if a[i] != b[i]), None)
    if first is None and len(a) != len(b):
        first = n
    goals = (library.goal_step, yours.goal_step)
    goal_text = ""
    if library.threshold is not None:
        def reached(step: int | None) -> str:
            return f"at step {step:,}" if step is not None else "not reached"

        goal_text = (f" Goal {library.threshold:g}: the library's {reached(goals[0])}, yours "
                     f"{reached(goals[1])}.")
    if n == 0:
        text = "No episode finished in either run yet, so there are no curves to compare."
    elif first is None:
        text = (f"The curves match: all {n} episode returns are equal to the library's on the "
                f"same seed.{goal_text}")
    else:
        text = (f"The curves part at episode {first + 1} of {max(len(a), len(b))} (the library "
                f"{a[first] if first < len(a) else '-'}, yours "
                f"{b[first] if first < len(b) else '-'}).{goal_text}")
        if first > 0:
            text += (" If every check passes, the parting is float32 rounding: under jax.jit XLA "
                     "fuses a·b + c into one rounding, so the same math in another order differs "
                     "in the last bit, and training amplifies it.")
    return Comparison(n, first, goals, text)


def refuse_training(report) -> str:
    """Why the learner's code may not train (``""`` if it may): it does not run, a case raises or
    runs out of time, it passes no check, or it fails under jax.numpy (which training needs)."""
    name = report.lab.name
    if report.syntax or report.load_error:
        first = (report.syntax or report.load_error).splitlines()[0]
        return f"Refused: your file does not run ({first}). `tutor lab check {name}` shows more."
    if any(r.status in ("error", "timeout") for r in report.results):
        return f"Refused: some cases raise or run out of time. `tutor lab check {name}` shows them."
    if report.passed == 0:
        return (f"Refused: your code passes none of the {report.total} checks, so it cannot "
                f"train anything yet. `tutor lab check {name}` says why.")
    if report.jax.status == "fail":
        return f"Refused: it does not run under jax.numpy, which training needs: {report.jax.message}"
    return ""


def verdict(runs: list) -> str:
    """The Train screen's last word on a lab's two runs (the library's first)."""
    return compare(runs[0], runs[1]).text if len(runs) == 2 else ""
