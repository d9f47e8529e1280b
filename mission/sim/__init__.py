"""Batch simulator: many vehicles of many independent scenarios integrated at once (RK4)."""
