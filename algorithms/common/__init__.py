"""Parts shared by the algorithms: networks, distributions, GAE, CG, replay, ..."""
