"""Aerodynamic models: coefficients, quasi-steady (Sec. III.A) and truth (Sec. III.B) kernels."""
