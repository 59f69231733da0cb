"""Figures drawn from the model (matplotlib, Agg backend)."""
