"""Plots; matplotlib is imported inside each function."""
