"""Bracket monomials evaluated at forms that are sums of powers of linear forms.

At a *Waring point* ``f = Σ_{j=1}^{r} c_j (ℓ_j · x)^n`` the raw coefficients are
``a_e = Σ_j c_j · multinomial(n; e) · ℓ_j^e``, so the umbral rule ``α^e ↦ a_e / multinomial``
sends every letter to ``Σ_j c_j [α ↦ ℓ_j]``: the umbral image of a bracket monomial is the
tensor network

    Σ_{σ: letters → {1..r}} Π_α c_{σ(α)} · Π_{brackets [α β …]} det(ℓ_{σ(α)}, ℓ_{σ(β)}, …),

one index of dimension r per letter and one r×…×r tensor ``det`` per bracket.  It is contracted
letter by letter in the order of :func:`network_order` (the greedy
:func:`~bracketalg.invariants.umbral.contraction_order`, improved by a search when costly), with
numpy int64 arithmetic modulo a prime below 2^28 (products and r-term sums fit in 63 bits); the
open frontier has ``r^f`` entries instead of the ``C(n+k−1, k−1)^f`` monomials of the symbolic
evaluator, so for plane quartics (r = 6 against 15) a degree-18 tableau costs a fraction of a
second.  Exact integer values come from several primes by the Chinese remainder theorem, with
an a-priori bound on the value.

Genericity: with r at least the generic Waring rank of the forms (Alexander–Hirschowitz:
⌈N/k⌉ for N coefficients, except quadrics (k) and the quartics in 3, 4, 5 variables and cubics
in 5), the map (c, ℓ) ↦ f is dominant, so a non-zero invariant composed with it is a non-zero
polynomial in (c, ℓ): random Waring points are as good as random coefficient points for
independence tests (Schwartz–Zippel in the c_j and the entries of ℓ_j).

The values are ``Π n!^d`` times the umbral image, as
:meth:`~bracketalg.invariants.umbral.UmbralEvaluator.evaluate_modular` computes at the
coefficient point :meth:`WaringPoint.coefficients` -- the two are interchangeable.
"""

from __future__ import annotations

import random
import string
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import permutations
from math import ceil, comb, factorial

import flint
import numpy as np

from bracketalg.errors import InputError
from bracketalg.invariants.forms import Form, multinomial
from bracketalg.invariants.groups import XI, Bracket
from bracketalg.invariants.umbral import contraction_order

__all__ = [
    "check_projective",
    "contract_network",
    "WARING_PRIME_BITS",
    "MAX_TERMS",
    "waring_primes",
    "generic_rank",
    "WaringPoint",
    "random_waring_points",
    "waring_value_mod",
    "waring_value",
    "waring_values",
    "network_order",
    "SEARCH_ABOVE",
    "det_tensor",
]

#: The primes of the numpy contraction are below 2^WARING_PRIME_BITS.
WARING_PRIME_BITS = 28
#: :func:`network_order` searches past the greedy order beyond this cost (entries).
SEARCH_ABOVE = 200_000
#: Waring points of more terms than this would overflow the int64 sums of the contraction.
MAX_TERMS = 2 ** (63 - 2 * 28)
_EXCEPTIONS = {(3, 4): 6, (4, 4): 10, (5, 4): 15, (5, 3): 8}


@lru_cache(maxsize=None)
def waring_primes(count: int) -> tuple[int, ...]:
    """The ``count`` largest primes below 2^WARING_PRIME_BITS, descending.

    >>> waring_primes(2)
    (268435399, 268435367)
    """
    out, q = [], 2**WARING_PRIME_BITS - 1
    while len(out) < count:
        if flint.fmpz(q).is_prime():
            out.append(q)
        q -= 2
    return tuple(out)


def generic_rank(form: Form) -> int:
    """The generic Waring rank of forms of this degree and number of variables.

    >>> generic_rank(Form(2, 7)), generic_rank(Form(3, 4)), generic_rank(Form(3, 2))
    (4, 6, 3)
    """
    k, n = form.nvars, form.degree
    if n == 1:
        return 1
    if n == 2:
        return k
    return _EXCEPTIONS.get((k, n), ceil(comb(n + k - 1, k - 1) / k))


@dataclass(frozen=True)
class WaringPoint:
    """``f = Σ_j weights[j] · (vectors[j] · x)^n`` with integer weights and vectors."""

    weights: tuple[int, ...]
    vectors: tuple[tuple[int, ...], ...]

    def coefficients(self, form: Form, p: int | None = None) -> list[int]:
        """The raw coefficients of f (in the order of ``form.exponents``), mod p if given."""
        out = []
        for e in form.exponents:
            total = 0
            for c, v in zip(self.weights, self.vectors, strict=True):
                term = c
                for x, m in zip(v, e, strict=True):
                    term *= x**m
                total += term
            total *= multinomial(e)
            out.append(total % p if p else total)
        return out


def random_waring_points(form: Form, count: int, rng: random.Random, bound: int,
                         rank: int | None = None) -> list[WaringPoint]:
    """``count`` Waring points of ``rank`` (default :func:`generic_rank`) terms with integer
    weights and vector entries uniform in [−bound, bound] (weights non-zero)."""
    r = generic_rank(form) if rank is None else rank
    out = []
    for _ in range(count):
        weights = tuple(rng.choice([-1, 1]) * rng.randint(1, bound) for _ in range(r))
        vectors = tuple(tuple(rng.randint(-bound, bound) for _ in range(form.nvars))
                        for _ in range(r))
        out.append(WaringPoint(weights, vectors))
    return out


def _permutations(k: int) -> list[tuple[tuple[int, ...], int]]:
    """The permutations of range(k) with their signs."""
    out = []
    for perm in permutations(range(k)):
        inversions = sum(perm[i] > perm[j] for i in range(k) for j in range(i + 1, k))
        out.append((perm, -1 if inversions % 2 else 1))
    return out


def det_tensor(vectors: np.ndarray) -> np.ndarray:
    """``det(v_{j1}, …, v_{jk})`` over all index tuples of the rows of ``vectors`` (r × k),
    by the Leibniz formula broadcast over the tuples, in the array's dtype (``object`` for
    exact integers, ``complex`` for :mod:`bracketalg.invariants.numeric`).

    >>> det_tensor(np.array([[1, 0], [0, 1]], dtype=object)).tolist()
    [[0, 1], [-1, 0]]
    """
    r, k = vectors.shape
    out = np.zeros((r,) * k, dtype=vectors.dtype)
    for perm, sign in _permutations(k):
        term = np.ones((r,) * k, dtype=vectors.dtype)
        for i, col in enumerate(perm):
            shape = [1] * k
            shape[i] = r
            term = term * vectors[:, col].reshape(shape)
        out = out + term if sign > 0 else out - term
    return out


def _bracket_tensor(point: WaringPoint, k: int) -> np.ndarray:
    """det(ℓ_{j1}, …, ℓ_{jk}) over all index tuples (exact Python ints, object array)."""
    r = len(point.vectors)
    return det_tensor(np.array([[int(x) for x in v] for v in point.vectors],
                               dtype=object).reshape(r, k))


def check_projective(monomial: Sequence[Bracket], k: int) -> None:
    """Raise :class:`InputError` unless every bracket of ``monomial`` is a k-letter
    determinant bracket (the only kind a Waring network evaluates)."""
    for b in monomial:
        if b.kind != "det" or XI in b.letters or len(b.letters) != k:
            raise InputError("Waring evaluation handles projective brackets only")


def waring_value_mod(monomial: Sequence[Bracket], nletters: int, form: Form,
                     points: Sequence[WaringPoint], q: int) -> list[int]:
    """``Π n!^d`` times the umbral image of ``monomial`` at each Waring point, mod the prime
    ``q`` (below 2^WARING_PRIME_BITS); the points are contracted together (a batch axis).

    >>> from bracketalg.invariants.umbral import LetterLayout, UmbralEvaluator
    >>> from bracketalg.invariants.forms import FormSystem
    >>> mono = (Bracket("det", (0, 1)),) * 4   # [ab]^4, the binary quartic's I
    >>> pt = random_waring_points(Form(2, 4), 1, random.Random(1), 9)[0]
    >>> q = waring_primes(1)[0]
    >>> ev = UmbralEvaluator(LetterLayout(FormSystem.of("binary", [4]), (0, 0)))
    >>> waring_value_mod(mono, 2, Form(2, 4), [pt], q) == ev.evaluate_modular(
    ...     mono, [pt.coefficients(Form(2, 4), q)], q)
    True
    """
    if q >= 2**WARING_PRIME_BITS:
        raise InputError(f"the prime must be below 2^{WARING_PRIME_BITS}")
    check_projective(monomial, form.nvars)
    if any(len(pt.weights) > MAX_TERMS for pt in points):
        raise InputError(f"Waring points of at most {MAX_TERMS} terms")
    if not points:
        return []
    tensors = [_bracket_tensor(pt, form.nvars) for pt in points]
    values = _contract_batch(monomial, nletters, form, tensors,
                             [pt.weights for pt in points], [q] * len(points))
    return [int(v) for v in values]


def _contract_batch(monomial, nletters: int, form: Form, tensors, weights, moduli,
                    scaled: bool = True) -> np.ndarray:
    """``Π n!^d`` (without ``scaled``: 1) times the tensor network's value for each batch
    entry b (its own bracket tensor, weights and modulus), in chunks that keep the frontier
    array under ~2^24 entries."""
    r = len(weights[0])
    order = network_order(tuple(monomial), nletters, r)
    widest = _widest_frontier(monomial, order)
    chunk = max(1, 2**24 // max(1, r**widest))
    out = np.zeros(len(moduli), dtype=np.int64)
    for lo in range(0, len(moduli), chunk):
        sl = slice(lo, lo + chunk)
        q = np.array(moduli[sl], dtype=np.int64)
        t = np.stack([np.array([int(x) for x in tb.ravel()], dtype=object).reshape(tb.shape)
                      % qq for tb, qq in zip(tensors[sl], moduli[sl], strict=True)]
                     ).astype(np.int64)
        w = np.array([[int(c) % qq for c in ws] for ws, qq in zip(weights[sl], moduli[sl],
                                                                     strict=True)],
                     dtype=np.int64)
        value = contract_network(monomial, order, t, w, q)
        scale = np.array([pow(factorial(form.degree), nletters if scaled else 0, int(qq))
                          for qq in q], dtype=np.int64)
        out[sl] = value * scale % q
    return out


def _order_cost(monomial, order, r: int) -> tuple[int, int]:
    """(Σ of the einsum outputs' sizes r^|frontier|, the widest frontier) of an order."""
    used = [False] * len(monomial)
    labels: set[int] = set()
    cost = widest = 0
    for a in order:
        for bi, b in enumerate(monomial):
            if not used[bi] and a in b.letters:
                used[bi] = True
                labels |= set(b.letters)
                cost += r ** len(labels)
        widest = max(widest, len(labels))
        labels.discard(a)
        cost += r ** len(labels)
    return cost, widest


@lru_cache(maxsize=4096)
def network_order(monomial: tuple[Bracket, ...], nletters: int, r: int,
                  tries: int = 48) -> tuple[int, ...]:
    """A letter order for the Waring network of rank ``r``: the best, by the summed size of
    the einsum outputs (:func:`_order_cost`), of the greedy
    :func:`~bracketalg.invariants.umbral.contraction_order` and ``tries`` randomised greedy
    orders (seeded by the monomial: deterministic), each step closing a letter whose
    frontier is within one of the smallest, at random -- searched only when
    the greedy order's cost passes :data:`SEARCH_ABOVE` entries (a try costs ~2-5 ms).

    >>> mono = (Bracket("det", (0, 1)),) * 4
    >>> network_order(mono, 2, 3)
    (0, 1)
    """
    best = tuple(contraction_order(monomial, nletters))
    best_cost = _order_cost(monomial, best, r)
    if best_cost[0] < SEARCH_ABOVE:  # cheap already: the search would cost more
        return best
    # seeded by the letters (ints hash alike in every process)
    rng = random.Random(hash(tuple(b.letters for b in monomial)) & 0xFFFFFFFF)
    for _ in range(tries):
        order = contraction_order(monomial, nletters, rng)
        cost = _order_cost(monomial, order, r)
        if cost < best_cost:
            best, best_cost = tuple(order), cost
    return best


def _widest_frontier(monomial, order) -> int:
    used = [False] * len(monomial)
    labels: set[int] = set()
    widest = 0
    for a in order:
        for bi, b in enumerate(monomial):
            if not used[bi] and a in b.letters:
                used[bi] = True
                labels |= set(b.letters)
        widest = max(widest, len(labels))
        labels.discard(a)
    return widest


def contract_network(monomial, order, tensor, weights, q=None) -> np.ndarray:
    """The network for a batch: ``tensor[b, j1..jk]``, ``weights[b, j]``, moduli ``q[b]``
    (int64 arithmetic mod q), or -- ``q`` None -- in the tensors' own (floating, complex)
    arithmetic."""
    letters = string.ascii_letters
    if max(order, default=0) >= len(letters):
        raise InputError(f"at most {len(letters)} letters")
    nb = tensor.shape[0]
    used = [False] * len(monomial)
    value = np.ones((nb,), dtype=tensor.dtype)
    labels: list[int] = []

    def reduce(arr):
        if q is None:
            return arr
        return arr % q.reshape((nb,) + (1,) * (arr.ndim - 1))

    for a in order:
        for bi, b in enumerate(monomial):
            if used[bi] or a not in b.letters:
                continue
            used[bi] = True
            out = labels + [x for x in b.letters if x not in labels]
            spec = ("..." + "".join(letters[x] for x in labels) + ",..."
                    + "".join(letters[x] for x in b.letters) + "->..."
                    + "".join(letters[x] for x in out))
            value = reduce(np.einsum(spec, value, tensor))
            labels = out
        if a not in labels:  # a letter in no bracket: only for degree-0 monomials
            return np.zeros(nb, dtype=tensor.dtype)
        spec = ("..." + "".join(letters[x] for x in labels) + ",..." + letters[a] + "->..."
                + "".join(letters[x] for x in labels if x != a))
        value = reduce(np.einsum(spec, value, weights))
        labels.remove(a)
    return value


def waring_value(monomial: Sequence[Bracket], nletters: int, form: Form,
                 point: WaringPoint) -> int:
    """The exact integer ``Π n!^d`` times the umbral image at an integer Waring point, by the
    Chinese remainder theorem over :func:`waring_primes` (as many as the a-priori bound
    ``n!^d · (Σ|c_j|)^d · max|det|^w`` needs; the primes are one batch of the contraction)."""
    return waring_values(monomial, nletters, form, [point])[0]


def waring_values(monomial: Sequence[Bracket], nletters: int, form: Form,
                  points: Sequence[WaringPoint]) -> list[int]:
    """:func:`waring_value` at several points of one rank, all (point, prime) pairs in one
    batch of the contraction.

    The umbral image itself is an integer at an integer point (a sum of products of weights
    and determinants), so it is what the primes recover, with the bound of the same network
    on ``|c_j|`` and ``|det|`` (every term counted positively: a float upper bound, widened
    by 10⁻⁶ for rounding); the factor ``Π n!^d`` is applied afterwards.

    >>> mono = (Bracket("det", (0, 1)),) * 2   # [ab]^2, the binary quadric's discriminant
    >>> pt = WaringPoint((1, 1), ((1, 0), (0, 1)))   # x^2 + y^2
    >>> waring_values(mono, 2, Form(2, 2), [pt, WaringPoint((1, 1), ((1, 1), (2, 2)))])
    [8, 0]
    """
    k = form.nvars
    check_projective(monomial, k)
    if not points:
        return []
    order = network_order(tuple(monomial), nletters, len(points[0].weights))
    tensors, weights, moduli, spans = [], [], [], []
    for point in points:
        tensor = _bracket_tensor(point, k)
        magnitude = contract_network(monomial, order, np.abs(tensor.astype(float))[None],
                              np.abs(np.array(point.weights, dtype=float))[None])[0]
        if np.isfinite(magnitude):
            bound = int(magnitude * (1 + 1e-6)) + 1
        else:  # beyond floats: the cruder bound (Σ|c_j|)^d · max|det|^w
            bound = (sum(abs(c) for c in point.weights) ** nletters
                     * max(abs(int(x)) for x in tensor.ravel()) ** len(monomial))
        count, modulus = 0, 1
        while count == 0 or modulus <= 2 * bound:
            count += 1
            modulus *= waring_primes(count)[-1]
        primes = waring_primes(count)
        spans.append((len(moduli), primes, modulus))
        tensors += [tensor] * count
        weights += [point.weights] * count
        moduli += list(primes)
    residues = _contract_batch(monomial, nletters, form, tensors, weights, moduli,
                               scaled=False)
    scale = factorial(form.degree) ** nletters
    out = []
    for lo, primes, modulus in spans:
        value = _crt([int(x) for x in residues[lo:lo + len(primes)]], primes)
        out.append(scale * (value - modulus if value > modulus // 2 else value))
    return out


def _crt(residues: Sequence[int], primes: Sequence[int]) -> int:
    value, modulus = 0, 1
    for r, q in zip(residues, primes, strict=True):
        t = (r - value) * pow(modulus, -1, q) % q
        value += modulus * t
        modulus *= q
    return value % modulus
