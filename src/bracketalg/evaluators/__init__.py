"""evaluators stage."""
