"""Communication graph (Definition 2, Assumption 1). Pure numpy on vehicle indices.

Vehicles are indices 0..N-1; ``out[i]`` is i's out-neighbour index or -1 (leaders are sinks).
``can_sense[i, j]`` is True when i can sense j.
"""

import numpy as np

NO_NEIGHBOUR = -1


def sensing_matrix(positions, sensing_range, explicit=None):
    """(N, N) bool: i senses j if within ``sensing_range`` (m), or as listed in ``explicit[i]``.

    ``explicit`` is a sequence of per-vehicle index lists or None (None entries use the range).
    """
    dist = _distances(positions)
    sense = dist <= sensing_range
    if explicit is not None:
        for i, listed in enumerate(explicit):
            if listed is not None:
                sense[i, :] = False
                sense[i, list(listed)] = True
    np.fill_diagonal(sense, False)
    return sense


def _distances(positions):
    """(N, N) pairwise distances; hypot, so no underflow (the agents use hypot too)."""
    positions = np.asarray(positions, dtype=float)
    d = positions[:, None, :] - positions[None, :, :]
    return np.hypot(d[..., 0], d[..., 1])


def nearest_graph(positions, is_leader, can_sense, fixed=None):
    """The paper's rule: each follower takes the nearest vehicle it senses (ties: lower index)."""
    n = len(is_leader)
    dist = np.where(can_sense, _distances(positions), np.inf)
    out = np.full(n, NO_NEIGHBOUR, dtype=np.int64)
    for i in range(n):
        if is_leader[i]:
            continue
        if fixed is not None and fixed[i] != NO_NEIGHBOUR:
            out[i] = fixed[i]
        elif np.isfinite(dist[i]).any():
            out[i] = int(np.argmin(dist[i]))
    return out


def nearest_connected_graph(positions, is_leader, can_sense, fixed=None):
    """Each follower takes the nearest sensed vehicle that already has a path to a leader.

    Grown like Prim's algorithm from the leaders: repeatedly the shortest sensed edge from an
    unconnected follower to a connected vehicle is added (ties: lower follower, then lower
    neighbour index). Fixed edges are kept as given. Assumption 1 then holds by construction
    for every follower that can sense anybody connected.
    """
    n = len(is_leader)
    dist = np.where(can_sense, _distances(positions), np.inf)
    out = np.full(n, NO_NEIGHBOUR, dtype=np.int64)
    if fixed is not None:
        for i in range(n):
            if not is_leader[i] and fixed[i] != NO_NEIGHBOUR:
                out[i] = fixed[i]
    while True:
        connected = hops_to_leader(out, is_leader)[0] >= 0
        open_followers = np.flatnonzero(~connected & ~np.asarray(is_leader) & (out == NO_NEIGHBOUR))
        if open_followers.size == 0:
            return out
        sub = dist[np.ix_(open_followers, np.flatnonzero(connected))]
        if not np.isfinite(sub).any():
            return out
        k, m = np.unravel_index(np.argmin(sub), sub.shape)
        out[open_followers[k]] = np.flatnonzero(connected)[m]


def hops_to_leader(out, is_leader):
    """Per vehicle: hops to a leader along ``out`` (-1: no path) and the root leader index (-1)."""
    n = len(out)
    hops = np.full(n, -1, dtype=np.int64)
    root = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        j, steps, seen = i, 0, set()
        while j != NO_NEIGHBOUR and not is_leader[j] and j not in seen:
            seen.add(j)
            j = out[j]
            steps += 1
        if j != NO_NEIGHBOUR and is_leader[j]:
            hops[i], root[i] = steps, j
    return hops, root


def explain_no_path(i, out, is_leader, can_sense):
    """Why follower ``i`` has no path to a leader, as (kind, chain of indices).

    kind is 'cycle' (the chain ends in a follower cycle, given as the cycle itself),
    'isolated' (the chain ends at a follower that senses nobody) or 'unconnected' (it ends at
    a follower that senses vehicles, none of which has a path).
    """
    chain, j = [], i
    while j != NO_NEIGHBOUR and j not in chain:
        chain.append(j)
        j = out[j]
    if j != NO_NEIGHBOUR:
        return "cycle", chain[chain.index(j) :]
    end = chain[-1]
    return ("isolated" if not can_sense[end].any() else "unconnected"), chain
