"""Edges of cvtlab: setup files, overrides, atomic output files."""
