"""The run layer: the stepping loop (``loop``), a pilot run's cost, the cross-check, progress
displays and the shipped scenarios."""
