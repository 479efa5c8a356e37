"""Figures: DataFrames in, files out. matplotlib is imported inside the functions (Agg backend)."""
