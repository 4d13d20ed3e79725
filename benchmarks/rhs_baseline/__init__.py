"""Frozen baseline of the RHS for benchmarks/rhs.py (see its modules)."""
