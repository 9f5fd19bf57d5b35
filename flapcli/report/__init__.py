"""Outputs: atomic files, run folders, manifests, tables and figures (never physics)."""
