"""The diverse-density search, compiled: bags, DD over bags (eq. (7)–(9)), its peaks, ρ, landmarks.

One call of :func:`add_bag` and one of :func:`search_round` make one identification round of
Algorithm 1 (MDD and DDCF alike): the bag and its label, the DD of the searched concepts, their
peaks, the running averages ρ and the landmark test.

One round of Algorithm 1 costs a few microseconds of arithmetic on the paper's domains; done as
a dozen numpy calls it cost ~100 µs of fixed overhead, the same for MDD and DDCF. These kernels
do the round in two calls on preallocated arrays (grown by doubling on the Python side).

Arithmetic, chosen so that the two DD accounting modes agree to the bit:

* A bag is stored as its sorted distinct observations (``instances[offsets[b]:offsets[b+1]]``).
* Bag b's contribution to concept c is ``log_none = Σ_j lt[c, j]`` over its instances in
  ascending order, where ``lt[c, j] = log(1 − Pr(B_bj ∈ c))``; a positive bag contributes
  ``log(1 − exp(log_none))`` (eq. (9), first line), a negative one ``log_none`` (second line).
* log DD(c) (eq. (8)) is the sum of the contributions of bags 0, 1, …, n−1, added in that order.
  The incremental mode continues the running sum from the first bag it has not seen; the full
  mode (Algorithm 1 as written) restarts from 0 every round. Both add the same numbers in the
  same order, so their results are identical.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.experimental import structref

#: The machine-independent work counters the DD kernels increment (``work[i]``): concepts whose
#: log DD was computed or brought up to date (a cached sum returned as is does not count), bag
#: terms of eq. (9) computed, and instance terms log(1 − Pr(B_ij ∈ c)) added into them.
WORK_COUNTS = ("dd_evaluations", "dd_bag_terms", "dd_instance_terms")


@structref.register
class DensityStateType(types.StructRef):
    """The numba type of :class:`DensityState` (field types taken from the constructor)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class DensityState(structref.StructRefProxy):
    """The bags, the labelling rule and the DD caches of one identifier, one compiled argument.

    The fields are the arrays of :class:`~landmark_rl.discovery.diverse_density.DiverseDensity`
    themselves (shared, not copied; see :data:`DENSITY_ARRAYS`) and its labelling rule
    (:data:`DENSITY_RULE`). A structref rather than a namedtuple: numba types a structref
    argument from one attribute, a namedtuple element by element in Python (about 2 µs per call
    for these 15 arrays, a tenth of a zigzag round). Built by :func:`new_density_state` when
    the arrays are made or grown, not per episode.
    """

    __slots__ = ()


#: The arrays of a :class:`DensityState`, in constructor order: bag storage (instances,
#: offsets, labels, lengths, sorted lengths, [n_bags, n_positive], the (O,) scratch mark, positive
#: bags per observation, bags as bit sets), the DD caches (lt[c, j] = log(1 − Pr(j ∈ c)), cached
#: sums, bags they cover, per-bag terms, pending marks) and the work counters.
DENSITY_ARRAYS = (
    "instances", "offsets", "labels", "lengths", "sorted_lengths", "counts", "mark",
    "positive_counts", "bag_bits", "lt", "sums", "valid_upto", "terms", "pending", "work",
)  # fmt: skip
#: The labelling rule of a :class:`DensityState`: the fixed step threshold (−1: adaptive), the
#: adaptive rule's quantile and window (0: every episode), truncated negative bags.
DENSITY_RULE = ("step_threshold", "quantile", "window", "truncate_negatives")
structref.define_proxy(DensityState, DensityStateType, (*DENSITY_ARRAYS, *DENSITY_RULE))


@njit(cache=True)
def _new_density_state(a, rule):  # pragma: no cover - compiled
    return DensityState(
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13],
        a[14], rule[0], rule[1], rule[2], rule[3],
    )  # fmt: skip


def new_density_state(arrays: tuple, rule: tuple) -> DensityState:
    """A :class:`DensityState` of the given arrays (:data:`DENSITY_ARRAYS` order, shared) and
    labelling rule (:data:`DENSITY_RULE`: int, float, int, bool)."""
    if len(arrays) != len(DENSITY_ARRAYS) or len(rule) != len(DENSITY_RULE):
        raise ValueError("density state: expected the arrays and rule fields in their order")
    step_threshold, quantile, window, truncate = rule
    return _new_density_state(
        tuple(arrays), (int(step_threshold), float(quantile), int(window), bool(truncate))
    )


@structref.register
class RoundStateType(types.StructRef):
    """The numba type of :class:`RoundState`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class RoundState(structref.StructRefProxy):
    """An identifier's running state and settings that every round of :func:`search_round`
    reads: one compiled argument, built once per identifier (the arrays are shared and
    updated in place on both sides).

    Fields (:data:`ROUND_FIELDS`): ``seen``, ``rho`` (running averages ρ), ``known_goals``,
    ``new_landmarks`` (output), ``full`` (``dd_update="full"``), ``min_support``,
    ``theta`` (θ) and ``static_distance`` (the static filter's distance).
    """

    __slots__ = ()


ROUND_FIELDS = (
    "seen", "rho", "known_goals", "new_landmarks", "full", "min_support", "theta", "static_distance"
)  # fmt: skip
structref.define_proxy(RoundState, RoundStateType, ROUND_FIELDS)


@njit(cache=True)
def _new_round_state(a, settings):  # pragma: no cover - compiled
    return RoundState(a[0], a[1], a[2], a[3], settings[0], settings[1], settings[2], settings[3])


def new_round_state(
    seen: np.ndarray,
    rho: np.ndarray,
    known_goals: np.ndarray,
    new_landmarks: np.ndarray,
    *,
    full: bool,
    min_support: float,
    theta: float,
    static_distance: float,
) -> RoundState:
    """A :class:`RoundState` over the given arrays (shared: (O,) bool, float64, bool, int64)."""
    return _new_round_state(
        (seen, rho, known_goals, new_landmarks),
        (bool(full), float(min_support), float(theta), float(static_distance)),
    )


@njit(cache=True)
def _log1m_probability(d, table, sigma, p_max):
    """log(1 − min(exp(−(d/σ)²), p_max)), 0 when unreachable; hop counts come from ``table``."""
    if not math.isfinite(d):
        return 0.0
    if d >= 0.0 and d < table.shape[0] and d == math.floor(d):
        return table[int(d)]
    return _log1m_formula(d, sigma, p_max)


@njit(cache=True)
def _log1m_formula(d, sigma, p_max):
    """log(1 − min(exp(−(d/σ)²), p_max)) with the C library's exp and log1p, scalar."""
    p = math.exp(-((d / sigma) ** 2))
    return math.log1p(-min(p, p_max))


@njit(cache=True)
def log1m_table(size, sigma, p_max):
    """log(1 − Pr) of the hop counts 0 … size − 1, by :func:`_log1m_formula`.

    Scalar C-library calls rather than numpy's ufuncs: numpy picks a SIMD implementation of exp
    and log1p by CPU (on an AVX-512 machine two of the first 300 entries differ in the last bit
    from the scalar ones, the one for d = 0 among them), and these values decide DD ties.
    """
    table = np.empty(size)
    for d in range(size):
        table[d] = _log1m_formula(float(d), sigma, p_max)
    return table


@njit(cache=True)
def refresh_columns(
    distances, columns, table, sigma, p_max, force, lt, sums, valid_upto, pending
):  # fmt: skip
    """Take new instance → concept distances for the given concept columns (in place).

    Args:
        distances: (O, O) float64, ``distances[j, c]`` from instance j to concept c.
        columns: int64 concept indices to refresh.
        table: log(1 − Pr) of hop counts 0, 1, … (:func:`log1m_table`, the same values as
            computing them here).
        sigma, p_max: σ and the cap, for distances that are not whole hop counts.
        force: drop the cached sums of every column, changed or not.
        lt: (O, O) float64, ``lt[c, j]`` = log(1 − Pr(j ∈ c)), updated in place.
        sums, valid_upto: cached log DD sums and the number of bags each covers; a column whose
            probabilities changed is reset to (0, 0): recomputed from the first bag.
        pending: the marks of :mod:`~landmark_rl.discovery.bag_terms`, cleared for such a column.
    """
    n = distances.shape[0]
    for t in range(columns.shape[0]):
        c = columns[t]
        changed = force
        for j in range(n):
            value = _log1m_probability(distances[j, c], table, sigma, p_max)
            if value != lt[c, j]:
                lt[c, j] = value
                changed = True
        if changed:
            sums[c] = 0.0
            valid_upto[c] = 0
            pending[c, :] = 0


@njit(cache=True)
def sorted_quantile(values, n, q):
    """``np.quantile(values[:n], q)`` of sorted values, without sorting again.

    numpy's default "linear" method with its arithmetic, so thresholds are bit-identical to it.
    The one implementation: the compiled round (:func:`add_bag`) and
    ``DiverseDensity.threshold`` (from Python) both call it.

    Args:
        values: a sorted numeric array of at least ``n`` entries.
        n: how many leading entries count (≥ 1).
        q: the quantile, in [0, 1].
    """
    virtual = (n - 1) * q
    if virtual >= n - 1:
        return float(values[n - 1])
    below = int(virtual)  # virtual ≥ 0: truncation is the floor
    gamma = virtual - below
    a = float(values[below])
    diff = float(values[below + 1]) - a
    b = float(values[below + 1])
    if gamma >= 0.5:  # numpy's _lerp: from the nearer end, monotone in q
        return b - diff * (1.0 - gamma)
    return a + diff * gamma


@njit(cache=True)
def index_range(values):
    """(min, max) of a non-empty int64 array, in one pass."""
    low = values[0]
    high = values[0]
    for t in range(1, values.shape[0]):
        v = values[t]
        if v < low:
            low = v
        elif v > high:
            high = v
    return low, high


@njit(cache=True)
def add_bag(observations, steps, success, dd):
    """Store one episode's bag and return its label (positive = success within the threshold).

    Args:
        observations: int64 o_0 … o_T of the episode (indices already checked).
        steps: the episode's length; success: whether it reached a goal.
        dd: the :class:`DensityState`; capacity for this bag is ensured by the caller. Its
            ``mark`` scratch is all False on entry and on return; ``sorted_lengths`` keeps the
            lengths sorted (the running quantile); ``positive_counts`` counts, per observation,
            the positive bags containing it; ``counts`` is [n_bags, n_positive]; ``bag_bits``
            holds the bags as bit sets (bit j of row b: j ∈ b). The rule: ``step_threshold``
            (−1: adaptive), ``quantile`` over the last ``window`` episodes (0: all of them);
            with ``truncate_negatives`` a negative bag holds only o_0 … o_⌊threshold⌋, what the
            agent saw within the step budget it failed (``DiscoveryParams.negative_bags``).
    """
    mark, instances, offsets, labels = dd.mark, dd.instances, dd.offsets, dd.labels
    lengths, sorted_lengths, counts, bag_bits = (
        dd.lengths,
        dd.sorted_lengths,
        dd.counts,
        dd.bag_bits,
    )
    positive_counts = dd.positive_counts
    step_threshold, quantile, window = dd.step_threshold, dd.quantile, dd.window
    n_bags = counts[0]
    lengths[n_bags] = steps
    # Insert into the sorted lengths (after equal values, as bisect.insort).
    i = n_bags
    while i > 0 and sorted_lengths[i - 1] > steps:
        sorted_lengths[i] = sorted_lengths[i - 1]
        i -= 1
    sorted_lengths[i] = steps
    if step_threshold >= 0:
        threshold = float(step_threshold)
    elif window > 0 and window < n_bags + 1:
        recent = np.sort(lengths[n_bags + 1 - window : n_bags + 1])
        threshold = sorted_quantile(recent, window, quantile)
    else:
        threshold = sorted_quantile(sorted_lengths, n_bags + 1, quantile)
    positive = success and steps <= threshold
    n_taken = observations.shape[0]
    if dd.truncate_negatives and not positive and threshold + 1.0 < n_taken:
        n_taken = int(threshold) + 1  # threshold ≥ 0: int() is the floor
    for t in range(n_taken):
        mark[observations[t]] = True
    start = offsets[n_bags]
    end = start
    for w in range(bag_bits.shape[1]):
        bag_bits[n_bags, w] = 0
    for j in range(mark.shape[0]):
        if mark[j]:
            mark[j] = False
            instances[end] = j
            end += 1
            bag_bits[n_bags, j >> 6] |= np.uint64(1) << np.uint64(j & 63)
            if positive:
                positive_counts[j] += 1.0
    offsets[n_bags + 1] = end
    labels[n_bags] = positive
    counts[0] = n_bags + 1
    if positive:
        counts[1] += 1
    return positive


@njit(cache=True, inline="always")  # hot: no call overhead
def bag_term(c, b, lt, instances, offsets, labels, work):
    """Bag b's term of log DD(c) (eq. (9)): log Pr(c | B_b), from Σ_j log(1 − Pr(B_bj ∈ c)) over
    its instances in ascending order — log(1 − Π) for a positive bag, the sum itself otherwise.
    Counts one bag term and the bag's instances in ``work`` (see :data:`WORK_COUNTS`)."""
    work[1] += 1
    work[2] += offsets[b + 1] - offsets[b]
    log_none = 0.0
    for t in range(offsets[b], offsets[b + 1]):
        log_none += lt[c, instances[t]]
    if labels[b]:
        return math.log(-math.expm1(log_none))
    return log_none


@njit(cache=True, inline="always")  # hot: no call overhead
def _log_dd_from(c, first_bag, total, lt, instances, offsets, labels, n_bags, work):
    """``total`` plus the contributions of bags first_bag … n_bags−1 to concept c (eq. (8)–(9))."""
    for b in range(first_bag, n_bags):
        total += bag_term(c, b, lt, instances, offsets, labels, work)
    return total


@njit(cache=True, inline="always")  # hot: no call overhead
def _intersects(bits, row, marks, c):
    """Whether bit sets ``bits[row]`` and ``marks[c]`` share a bit."""
    for w in range(bits.shape[1]):
        if bits[row, w] & marks[c, w]:
            return True
    return False


@njit(cache=True, inline="always")  # hot: no call overhead
def _has_marks(pending, c):
    for w in range(pending.shape[1]):
        if pending[c, w]:
            return True
    return False


@njit(cache=True, inline="always")  # hot: no call overhead
def evaluate(
    c, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms, bag_bits, pending, work
):  # fmt: skip
    """Bring log DD(c) up to date over all ``n_bags`` bags (eq. (8)) and return it.

    The sum continues from the first bag it has not seen; if instances of c changed probability
    (``pending``, :mod:`~landmark_rl.discovery.bag_terms`), the terms of the bags holding one are
    recomputed first and all terms added again from the first bag. Either way each term is
    stored in ``terms[c, b]`` and the result equals :func:`_log_dd_from` over all bags, to the
    bit (the same numbers added in the same order).
    """
    upto = valid_upto[c]
    if _has_marks(pending, c):
        total = 0.0
        for b in range(n_bags):
            if b >= upto or _intersects(bag_bits, b, pending, c):
                terms[c, b] = bag_term(c, b, lt, instances, offsets, labels, work)
            total += terms[c, b]
        pending[c, :] = 0
    else:
        total = sums[c]
        for b in range(upto, n_bags):
            term = bag_term(c, b, lt, instances, offsets, labels, work)
            terms[c, b] = term
            total += term
    sums[c] = total
    valid_upto[c] = n_bags
    return total


@njit(cache=True, inline="always")  # hot: no call overhead
def _dd_from_first(c, lt, instances, offsets, labels, n_bags, work):
    """log DD(c) recomputed from the first bag (``dd_update="full"``); counts an evaluation."""
    work[0] += 1
    return _log_dd_from(c, 0, 0.0, lt, instances, offsets, labels, n_bags, work)


@njit(cache=True, inline="always")  # hot: no call overhead
def _dd_cached(c, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms, bag_bits,
               pending, work):  # fmt: skip
    """log DD(c) brought up to date by :func:`evaluate`, or the cached sum as it is.

    Counts an evaluation in ``work[0]`` unless the cached sum is returned as it is. The callers
    read the :class:`DensityState` fields once per call, not per concept: each field read of a
    structref counts a reference."""
    if valid_upto[c] < n_bags or _has_marks(pending, c):
        work[0] += 1
        return evaluate(c, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms,
                        bag_bits, pending, work)  # fmt: skip
    return sums[c]


@njit(cache=True)
def update_sums(concepts, full, dd, out):
    """log DD of the given concepts over all bags of ``dd`` (a :class:`DensityState`), into
    ``out``.

    ``full``: recomputed from the first bag (Algorithm 1 as written; the caches are not
    touched); otherwise brought up to date by :func:`evaluate`. The same values either way.
    """
    lt, instances, offsets, labels, work = dd.lt, dd.instances, dd.offsets, dd.labels, dd.work
    sums, valid_upto, terms, pending = dd.sums, dd.valid_upto, dd.terms, dd.pending
    bag_bits = dd.bag_bits
    n_bags = dd.counts[0]
    for t in range(concepts.shape[0]):
        c = concepts[t]
        if full:
            out[t] = _dd_from_first(c, lt, instances, offsets, labels, n_bags, work)
        else:
            out[t] = _dd_cached(c, lt, instances, offsets, labels, n_bags, sums, valid_upto,
                                terms, bag_bits, pending, work)  # fmt: skip


@njit(cache=True)
def search_round(search, hood, hood_size, landmarks, distances, log_dd, peaks, dd, state):
    """DD peak search with the "graph" rule, ρ update, threshold and static filter (Algorithm 1).

    A searched concept is a peak when no seen concept within the radius (``hood``) has a
    higher DD and its DD > 0; with ``min_support`` > 0 it must also be in at least that fraction
    of the positive bags. Each peak gets ρ_c += 1; a peak that is not yet a landmark becomes one
    when ρ_c > θ and its distance to every known goal exceeds ``static_distance``. ρ decay is
    left to the caller (it happens in every round, searched or not).

    A concept's DD is computed only when a decision needs it: a searched concept first, then
    its neighbours one by one until one has a higher DD. A sum that is not needed stays behind
    and later continues from the first bag it has not seen, with the same numbers in the same
    order, so the decisions and every value computed are those of evaluating everything.

    Args:
        search: (O,) bool, the searched concepts (MDD: C, DDCF: C_f).
        hood, hood_size: adjacency lists of the pairs 1..peak_radius hops apart: the concepts
            compared with c are ``hood[c, :hood_size[c]]`` (those seen).
        landmarks: (O,) bool, the landmarks so far (a concept marked here never becomes a new
            one); updated.
        distances: (O, O) instance → concept distances in force (the static filter).
        log_dd, peaks: (O,) outputs: log DD of the evaluated concepts (NaN elsewhere), peaks.
        dd: the :class:`DensityState` (bags and DD caches; ``work`` counters incremented).
        state: the :class:`RoundState`: ``seen``, ``rho`` (updated), ``known_goals``, the
            settings, and ``new_landmarks``, the output: the new landmarks in ascending order.

    Returns:
        (number of new landmarks, |C|, size of the search set).
    """
    seen, rho, known_goals, new = state.seen, state.rho, state.known_goals, state.new_landmarks
    full, min_support, theta = state.full, state.min_support, state.theta
    static_distance = state.static_distance
    positive_counts = dd.positive_counts
    lt, instances, offsets, labels, work = dd.lt, dd.instances, dd.offsets, dd.labels, dd.work
    sums, valid_upto, terms, pending = dd.sums, dd.valid_upto, dd.terms, dd.pending
    bag_bits = dd.bag_bits
    n_bags = dd.counts[0]
    n = seen.shape[0]
    n_positive = dd.counts[1]
    for c in range(n):
        log_dd[c] = np.nan
        peaks[c] = False
    n_seen = 0
    n_search = 0
    n_new = 0
    for c in range(n):
        if seen[c]:
            n_seen += 1
        if not search[c]:
            continue
        n_search += 1
        if min_support > 0.0 and not positive_counts[c] / n_positive >= min_support:
            continue
        if math.isnan(log_dd[c]):
            if full:
                log_dd[c] = _dd_from_first(c, lt, instances, offsets, labels, n_bags, work)
            else:
                log_dd[c] = _dd_cached(c, lt, instances, offsets, labels, n_bags, sums,
                                       valid_upto, terms, bag_bits, pending, work)  # fmt: skip
        value = log_dd[c]
        if not math.isfinite(value):
            continue  # DD = 0 contradicts a positive bag: never a peak
        beaten = False
        for t in range(hood_size[c]):
            other = hood[c, t]
            if not seen[other]:
                continue
            if math.isnan(log_dd[other]):
                if full:
                    log_dd[other] = _dd_from_first(other, lt, instances, offsets, labels,
                                                   n_bags, work)  # fmt: skip
                else:
                    log_dd[other] = _dd_cached(other, lt, instances, offsets, labels, n_bags,
                                               sums, valid_upto, terms, bag_bits, pending,
                                               work)  # fmt: skip
            if log_dd[other] > value:
                beaten = True
                break
        if beaten:
            continue
        peaks[c] = True
        rho[c] += 1.0
        if landmarks[c] or rho[c] <= theta:
            continue
        far = True  # static filter: far enough from every goal observation the agent knows
        for g in range(n):
            if known_goals[g] and not distances[c, g] > static_distance:
                far = False
                break
        if not far:
            continue
        landmarks[c] = True
        new[n_new] = c
        n_new += 1
    return n_new, n_seen, n_search
