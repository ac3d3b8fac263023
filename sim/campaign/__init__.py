"""Campaigns: rsplan sweep (one plan, many perturbed models, batched rollouts or Ray) and rsplan verify
(a suite of tasks against their expectations)."""
