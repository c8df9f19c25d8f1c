"""Independent formulations used as test oracles and benchmark baselines."""
