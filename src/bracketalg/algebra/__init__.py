"""The shared algebra core: exact polynomials, linear algebra, standard tableaux.

Both wings of the project (invariants and geometry) build on this package and never on
each other.
"""

from bracketalg.algebra.linalg import (
    DEFAULT_PRIME,
    PRIME_1_MOD_4,
    IncrementalEchelon,
    lll_reduce,
    nullspace_exact,
    nullspace_mod_p,
    primitive_vector,
    rank_exact,
    rank_mod_p,
    rref_mod_p,
    saturated_kernel_basis,
)
from bracketalg.algebra.polynomials import (
    PolynomialRing,
    is_identifier,
    parse_polynomial,
    polynomial_to_string,
    primitive_integer_polynomial,
)

__all__ = [
    "DEFAULT_PRIME", "PRIME_1_MOD_4", "IncrementalEchelon", "lll_reduce", "nullspace_exact",
    "nullspace_mod_p", "primitive_vector", "rank_exact", "rank_mod_p", "rref_mod_p",
    "saturated_kernel_basis", "PolynomialRing", "is_identifier", "parse_polynomial",
    "polynomial_to_string", "primitive_integer_polynomial",
]
