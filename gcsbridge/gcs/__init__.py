"""GCS trajectory optimization (Marcucci et al. 2023) in CVXPY."""
