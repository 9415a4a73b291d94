"""Parts shared by the algorithms: networks, distributions, GAE, CG, replay, ...

Importing this package also asks XLA (if it has not started yet) to skip LLVM's expensive
optimisation passes: on this CPU it cuts the compile time of a PPO update from ~11 s to ~3 s
while the compiled update runs as fast (bench/RESULTS.md). Set XLA_FLAGS yourself to override.
"""

import os as _os

if "xla_llvm_disable_expensive_passes" not in _os.environ.get("XLA_FLAGS", ""):
    _os.environ["XLA_FLAGS"] = (
        _os.environ.get("XLA_FLAGS", "") + " --xla_llvm_disable_expensive_passes=true"
    ).strip()
