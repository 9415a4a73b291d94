"""Play a finished run's policy in the env view: its best evaluated parameters (best.npz) when the
run kept them, else its final ones, frame by frame, so the env view shows what was learned
instead of freezing on the last live frame."""

from __future__ import annotations

import threading
from pathlib import Path


class Replay:
    """Steps the env with a saved policy on a background thread; ``frame`` is the latest text."""

    FPS = 25

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        self.frame = ""
        self.source = ""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rl-tutor-replay", daemon=True)

    def start(self) -> Replay:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        try:
            self._play()
        except Exception as exc:  # a replay is a view: it must never take the screen down
            self.frame = f"(cannot play this run's policy: {type(exc).__name__}: {exc})"

    def _play(self) -> None:
        from algorithms import rundir
        from algorithms.common.envs import make_env
        from algorithms.common.episodes import play_episode
        from algorithms.common.evaluation import EVAL_SEED_OFFSET

        run = rundir.load_run(self.run_dir)
        which = "best" if run.has_params("best") else "final"
        from tutor.render.words import best_eval_words

        best = best_eval_words(run.summary.get("best_eval")) if which == "best" else ""
        self.source = f"best.npz, {best}" if best else f"its {which} parameters"
        policy = run.policy(which)
        env = make_env(run.env_id, render_mode="ansi")
        seed = run.config.seed + EVAL_SEED_OFFSET
        try:
            while not self._stop.is_set():
                for step in play_episode(env, policy, seed):
                    self.frame = (f"{env.render()}\n  acting: {self.source}; this episode's "
                                  f"return so far {step.episode_return:.1f}")
                    if self._stop.wait(1 / self.FPS):
                        return
                seed += 1
        finally:
            env.close()
