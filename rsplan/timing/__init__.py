"""Timing a straight segment: the paper's quintic velocity profile (Eq. 35-40) and the segment's sample
times."""
