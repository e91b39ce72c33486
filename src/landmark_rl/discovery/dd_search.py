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
from numba import njit

#: The machine-independent work counters the DD kernels increment (``work[i]``): concepts whose
#: log DD was computed or brought up to date (a cached sum returned as is does not count), bag
#: terms of eq. (9) computed, and instance terms log(1 − Pr(B_ij ∈ c)) added into them.
WORK_COUNTS = ("dd_evaluations", "dd_bag_terms", "dd_instance_terms")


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
def add_bag(
    observations, steps, success, mark, instances, offsets, labels, lengths, sorted_lengths,
    positive_counts, counts, step_threshold, quantile, window, truncate_negatives, bag_bits,
):  # fmt: skip
    """Store one episode's bag and return its label (positive = success within the threshold).

    Args:
        observations: int64 o_0 … o_T of the episode (indices already checked).
        steps: the episode's length; success: whether it reached a goal.
        mark: (O,) bool scratch, all False on entry and on return.
        instances, offsets, labels, lengths: bag storage; capacity for this bag is ensured by
            the caller.
        sorted_lengths: the lengths so far, kept sorted (the running quantile).
        positive_counts: (O,) per observation, the number of positive bags containing it.
        counts: int64 [n_bags, n_positive], updated.
        step_threshold: a fixed threshold, or −1 for the adaptive rule.
        quantile, window: the adaptive rule's quantile, over the last ``window`` episodes
            (0: all of them).
        truncate_negatives: a negative bag holds only o_0 … o_⌊threshold⌋, what the agent saw
            within the step budget it failed (``DiscoveryParams.negative_bags``).
        bag_bits: (capacity, ⌈O/64⌉) uint64, the bags as bit sets (bit j of row b: j ∈ b).
    """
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
    if truncate_negatives and not positive and threshold + 1.0 < n_taken:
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
def _dd_now(c, full, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms, bag_bits,
            pending, work):  # fmt: skip
    """log DD(c) over all bags: from the first bag (``full``) or by :func:`evaluate`.

    Counts an evaluation in ``work[0]`` unless the cached sum is returned as it is."""
    if full:
        work[0] += 1
        return _log_dd_from(c, 0, 0.0, lt, instances, offsets, labels, n_bags, work)
    if valid_upto[c] < n_bags or _has_marks(pending, c):
        work[0] += 1
        return evaluate(c, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms,
                        bag_bits, pending, work)  # fmt: skip
    return sums[c]


@njit(cache=True)
def update_sums(
    concepts, full, lt, instances, offsets, labels, n_bags, sums, valid_upto, terms, bag_bits,
    pending, out, work,
):  # fmt: skip
    """log DD of the given concepts over all ``n_bags`` bags, into ``out``.

    ``full``: recomputed from the first bag (Algorithm 1 as written; the caches are not
    touched); otherwise brought up to date by :func:`evaluate`. The same values either way.
    """
    for t in range(concepts.shape[0]):
        out[t] = _dd_now(concepts[t], full, lt, instances, offsets, labels, n_bags, sums,
                         valid_upto, terms, bag_bits, pending, work)  # fmt: skip


@njit(cache=True)
def search_round(
    search, hood, hood_size, seen, full, lt, instances, offsets, labels, counts, sums,
    valid_upto, terms, bag_bits, pending, positive_counts, min_support, rho, landmarks,
    known_goals, distances, theta, static_distance, log_dd, peaks, new, work,
):  # fmt: skip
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
        sums, valid_upto, terms, bag_bits, pending: the DD caches (:func:`evaluate`).
        log_dd, peaks: (O,) outputs: log DD of the evaluated concepts (NaN elsewhere), peaks.
        new: (O,) int64 output, the new landmarks in ascending order.
        work: int64 counters (:data:`WORK_COUNTS`), incremented.

    Returns:
        (number of new landmarks, |C|, size of the search set).
    """
    n = seen.shape[0]
    n_bags = counts[0]
    n_positive = counts[1]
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
        if math.isnan(log_dd[c]):  # (checked here: a call passing a dozen arrays costs more)
            log_dd[c] = _dd_now(c, full, lt, instances, offsets, labels, n_bags, sums,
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
                log_dd[other] = _dd_now(other, full, lt, instances, offsets, labels, n_bags,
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
