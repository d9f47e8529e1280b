"""Gust streams as arrays for the turbulence tests: many vehicles' Dryden gusts driven by the
counter-based noise (vehicles.turbulence.gust_normals), stepped together."""

import numpy as np

from vehicles.turbulence import gust_initial, gust_normals, gust_output, gust_step


def update_normals(keys: np.ndarray, update: int) -> np.ndarray:
    """(3, N) standard normals of gust update ``update`` (0: the initial state) of each stream."""
    return np.array(gust_normals(keys, np.full(keys.shape, update, dtype=np.uint64)))


def gust_streams(coef: np.ndarray, keys: np.ndarray, n_steps: int) -> np.ndarray:
    """(n_steps, 2, N): ``(u_g, v_g)`` after updates 1..n_steps of the streams ``keys``, all with
    the gust coefficients ``coef`` (vehicles.turbulence.gust_coefficients)."""
    state = gust_initial(np.tile(coef, (len(keys), 1)), update_normals(keys, 0).T).T
    out = np.empty((n_steps, 2, len(keys)))
    for k in range(n_steps):
        state = np.array(gust_step(*state, *update_normals(keys, k + 1), *coef[:9]))
        out[k] = gust_output(*state, coef[9], coef[10])
    return out
