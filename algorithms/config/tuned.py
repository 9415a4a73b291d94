"""Settings that differ from an algorithm's defaults on one env: what the benches found it needs
there (``bench/train_onpolicy.py``, ``bench/train_offpolicy.py``; figures in bench/RESULTS.md).

A Config's defaults are tuned for its family's usual env (the cart-pole); a learner who picks
another env gets these on top, from the CLI (``tutor train ppo --env mini_envs/Reacher-v0``), the
Train form and the experiments alike (``parse_config(..., env_id=...)``). Each setting is a
``--set`` text, so it is checked by the Config's own rules, and a learner's ``--set`` wins over it.

"""

from __future__ import annotations

from mini_envs.catalog import REACHER as _REACHER

#: What every on-policy algorithm needs on the reacher (bench/RESULTS.md, section train_onpolicy,
#: has the ablation): normalised observations (angles, metres and rad/s differ by 10-100x);
#: γ = 0.95 for a 50-step episode without terminal states (at 0.99 or 0.98 PPO ends near 10-20%
#: success); 64 envs x 50 steps, one whole episode of each env per rollout; and a floor under the
#: state-independent log σ: left free, σ shrinks from 0.6 to 0.06 within 500k steps, the policy
#: stops exploring and settles for arriving late (20-50% success), while held at σ ≥ e^-0.5 ≈ 0.61
#: it keeps finding faster approaches (the deterministic policy evaluated is the mean).
_REACHER_ON_POLICY = {
    "normalize_obs": "true",
    "gamma": "0.95",
    "num_envs": "64",
    "num_steps": "50",
    "init_log_std": "-0.5",
    "log_std_floor": "-0.5",
}

_REACHER_OFF_POLICY = {"gamma": "0.95", "hidden_sizes": "128,128", "total_steps": "100000"}

#: (algorithm, env id) -> knob -> value, as ``--set`` would write it.
TUNED: dict[tuple[str, str], dict[str, str]] = {
    # 80% success at 150-250k steps on held-out seeds 100-103; α = 2e-3 (1e-3, 3e-4: slower);
    # the default 10 epochs of 4 minibatches, of 800 samples here (5 epochs of 2: far slower)
    ("ppo", _REACHER): {
        **_REACHER_ON_POLICY,
        "gae_lambda": "0.95",
        "learning_rate": "0.002",
        "total_steps": "500000",
    },
    # TRPO and NPG: the same, and a critic that learns faster (V_φ's step 3e-3 from 1e-3, 10
    # passes from 5): 80% near 150-250k steps on seeds 100-101 (with the default critic 250-350k)
    ("trpo", _REACHER): {
        **_REACHER_ON_POLICY,
        "gae_lambda": "0.95",
        "value_learning_rate": "0.003",
        "value_epochs": "10",
        "total_steps": "500000",
    },
    ("npg", _REACHER): {
        **_REACHER_ON_POLICY,
        "gae_lambda": "0.95",
        "value_learning_rate": "0.003",
        "value_epochs": "10",
        "total_steps": "500000",
    },
    # REINFORCE: one step per rollout needs Adam and normalised advantages here (chapter 0's SGD
    # on raw Ĝ − V is the cart-pole's lesson); 80% near 0.9-1.2M steps on seeds 100-101
    ("reinforce", _REACHER): {
        **_REACHER_ON_POLICY,
        "optimizer": "adam",
        "learning_rate": "0.003",
        "normalize_advantages": "true",
        "value_epochs": "10",
        "total_steps": "1500000",
    },
    # SAC and TD3: γ = 0.95 for the 50-step episode and 128x128 networks (chosen from seed-0
    # trials of SAC; bench/train_offpolicy.py's sac-reacher and td3-reacher rows train with them:
    # 80% success at 25-60k steps on seeds 0-4)
    ("sac", _REACHER): _REACHER_OFF_POLICY,
    ("td3", _REACHER): _REACHER_OFF_POLICY,
}


def tuned_settings(algo: str, env_id: str | None) -> list[str]:
    """The ``key=value`` settings tuned for ``algo`` on ``env_id`` ([] if none are)."""
    if not env_id:
        return []
    return [f"{key}={value}" for key, value in TUNED.get((algo, env_id), {}).items()]
