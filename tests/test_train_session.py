"""The training process behind the Train screen, without the UI: its stream and its env view."""

import time

from algorithms.config import parse_config
from algorithms.rundir import read_history
from tutor.runs.session import TrainingSession
from tutor.runs.spec import RunSpec


def run_to_end(session: TrainingSession, timeout: float = 240.0) -> list[str]:
    frames = []
    start = time.monotonic()
    while session.running and time.monotonic() - start < timeout:
        session.poll()
        if session.frame and (not frames or frames[-1] != session.frame):
            frames.append(session.frame)
        time.sleep(0.05)
    session.poll()
    return frames


def test_env_view_acts_with_the_policy_being_trained(tmp_path):
    session = TrainingSession(RunSpec("ppo", "mini_envs/CartPole-v0",
                                      parse_config("ppo", steps=6144),
                                      out=str(tmp_path / "run"), frame_every=0.05))
    session.start()
    frames = run_to_end(session)
    assert session.data.status == "budget", session.data.message
    assert frames and any("acting: policy being trained" in f for f in frames)
    assert "x =" in frames[-1]  # the cart-pole's own ansi frame


def test_a_failing_run_reaches_the_ui_as_an_error(tmp_path):
    # the process trains what it is given (the CLI and the form check the env first): a failure
    # there comes back as one line, and the run directory records it too
    session = TrainingSession(RunSpec("ppo", "NoSuchEnv-v9", parse_config("ppo", steps=1000),
                                      out=str(tmp_path / "run")))
    session.start()
    run_to_end(session, timeout=60)
    assert session.data.status == "error"
    assert "training failed" in session.data.message and "NoSuchEnv" in session.data.message
    assert read_history(tmp_path / "run").status == "error"


def test_recorded_run_rebuilds_the_same_series(tmp_path):
    session = TrainingSession(RunSpec("ppo", "mini_envs/CartPole-v0",
                                      parse_config("ppo", steps=2048),
                                      out=str(tmp_path / "run"), frame_every=0))
    session.start()
    run_to_end(session)
    again = read_history(tmp_path / "run")
    assert again.returns.ys == session.data.returns.ys
    assert again.metrics["approx_kl"].ys == session.data.metrics["approx_kl"].ys
    assert again.status == "budget"


def test_following_a_run_reads_what_the_whole_file_reads(tmp_path):
    # the live view follows metrics.jsonl by offsets; the runs browser reads it whole: one rule
    from algorithms import rundir

    path = tmp_path / rundir.METRICS
    lines = [b'{"kind": "update", "step": 1}\n', b'{"no kind": 1}\n', b'\xff garbage\n',
             b'[1, 2]\n', b'{"kind": "episode", "step": 2}\n']
    seen, offset = [], 0
    with open(path, "wb") as f:
        for line in lines:
            half = len(line) // 2
            f.write(line[:half])
            f.flush()
            events, offset = rundir.read_new_events(tmp_path, offset)
            seen += events  # half a line waits for the rest
            f.write(line[half:])
            f.flush()
            events, offset = rundir.read_new_events(tmp_path, offset)
            seen += events
    assert seen == rundir.read_events(tmp_path)
    assert [e["step"] for e in seen] == [1, 2]
    assert rundir.read_new_events(tmp_path, offset) == ([], offset)
    assert rundir.read_new_events(tmp_path / "missing", 0) == ([], 0)
