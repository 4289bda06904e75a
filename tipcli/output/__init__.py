"""Output layer: CSV tables, summary.json and PNG figures, written atomically."""
