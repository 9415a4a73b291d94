"""Parts shared by the algorithms: networks, distributions, GAE, CG, the replay buffer, the loops.

``onpolicy`` and ``offpolicy`` hold the two training loops (one contract, described in ``loop``);
``jax_setup`` holds the XLA options and the compilation cache a run starts with.
"""
