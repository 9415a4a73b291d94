"""Parts shared by the algorithms: networks, distributions, GAE, CG, replay, ...

Importing this package also sets two XLA options (if XLA has not started yet), each only when
XLA_FLAGS does not mention it already, so you can override either:

* ``xla_llvm_disable_expensive_passes=true`` skips LLVM's expensive optimisation passes: on
  this CPU it cuts the compile time of a PPO update from ~11 s to ~3 s while the compiled update
  runs as fast;
* ``xla_cpu_enable_concurrency_optimized_scheduler=false`` runs an update's small kernels in
  program order instead of scheduling independent ones onto other threads, which for networks
  this size only adds hand-offs: PPO's update runs ~15% faster, the others a few per cent, with
  identical results (bench/RESULTS.md).
"""

import os as _os

_XLA_DEFAULTS = {
    "xla_llvm_disable_expensive_passes": "true",
    "xla_cpu_enable_concurrency_optimized_scheduler": "false",
}

for _name, _value in _XLA_DEFAULTS.items():
    if _name not in _os.environ.get("XLA_FLAGS", ""):
        _os.environ["XLA_FLAGS"] = (
            _os.environ.get("XLA_FLAGS", "") + f" --{_name}={_value}"
        ).strip()
