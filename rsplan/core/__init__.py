"""What every part of rsplan shares: the error types, rotations (unit quaternions), the reasons and
verdicts a plan concludes with, the work budgets, the planar grid, the chain-kind base, JSON and
MuJoCo warnings."""
