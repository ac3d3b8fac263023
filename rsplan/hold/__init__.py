"""Holding the base: the base-preserving distribution and its brackets, joint paths that keep the base
inside a band or turn it to a goal attitude, and the hold planner's stage."""
