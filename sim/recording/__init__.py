"""What a run writes: its files as one transaction, and the MCAP (Foxglove) and Rerun recordings,
planar and spatial."""
