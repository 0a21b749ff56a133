"""invariants stage."""
