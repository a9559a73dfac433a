"""Agglomerates: particles joined by liquid bridges or contacts, in a (periodic) box.

:func:`find` takes positions, radii and the box, and either the bridged pairs (from fix
wet/bridge, as indices or as atom tags) or a distance criterion (surface gap <= ``gap``,
e.g. 0 for contacts or the Lian rupture distance of the bridge volume,
:func:`wetbridge.forces.rupture_distance`). Pairs within the criterion come from a
``scipy.spatial.cKDTree`` with ``boxsize`` (periodic images); the agglomerates are the
connected components of the bond graph (``scipy.sparse.csgraph.connected_components``).

**Percolation (false fluidization).** An agglomerate spans the periodic domain when it is
connected to its own periodic image. Each bond carries its minimum-image vector; the
particles of a cluster are unwrapped along a breadth-first spanning tree, and every bond not
in the tree closes a loop whose winding vector ``w = (u_i + d_ij - u_j) / L`` is an integer
vector; the cluster spans if some w is nonzero. The rank of the winding vectors (1: a
column or sheet wrapped along one direction, 2, 3: a network wrapped in all three) is
reported as ``span_dim``. A cluster that merely crosses a periodic face has only zero
windings, however large its extent; a tree (no loop) cannot span. Minimum images are unique
when the box is longer than twice the longest bond along every periodic axis (checked).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree


class AgglomerateError(ValueError):
    """Bad input to the agglomerate finder (names the argument and what is allowed)."""


@dataclass
class Agglomerates:
    labels: np.ndarray        # cluster of each particle (0..n_clusters-1; by decreasing size)
    sizes: np.ndarray         # particles per cluster (decreasing)
    spans: np.ndarray         # per cluster: connected to its own periodic image
    span_dim: np.ndarray      # per cluster: rank of its winding vectors (0 = does not span)
    bonds: np.ndarray         # (m, 2) bonded particle indices (i < j)
    windings: dict = field(default_factory=dict)   # cluster -> (k, 3) distinct nonzero windings

    @property
    def n_clusters(self) -> int:
        return int(self.sizes.size)

    @property
    def largest(self) -> int:
        return int(self.sizes[0]) if self.sizes.size else 0

    @property
    def largest_fraction(self) -> float:
        return self.largest / max(1, self.labels.size)

    @property
    def false_fluidization(self) -> bool:
        """One agglomerate spans the periodic domain."""
        return bool(self.spans.any())

    def size_distribution(self) -> np.ndarray:
        """counts[s] = number of agglomerates of s particles (s = 0 .. largest)."""
        return np.bincount(self.sizes, minlength=self.largest + 1)

    def summary(self) -> dict:
        s = self.sizes.astype(float)
        n = max(1.0, s.sum())
        return dict(particles=int(self.labels.size), clusters=self.n_clusters, largest=self.largest,
                    largest_fraction=self.largest_fraction, mean_size=float(s.mean()) if s.size else 0.0,
                    mean_size_weighted=float((s * s).sum() / n),      # size seen by a random particle
                    singles=int((self.sizes == 1).sum()), bonds=int(self.bonds.shape[0]),
                    spans=self.false_fluidization,
                    span_dim=int(self.span_dim.max()) if self.span_dim.size else 0)


def _box(box, x):
    """(lo, L, periodic) from box = (L,) * 3, or {'lo': ..., 'hi': ..., 'periodic': ...}."""
    if isinstance(box, dict):
        lo = np.asarray(box.get("lo", (0.0, 0.0, 0.0)), float)
        hi = np.asarray(box["hi"], float)
        L = hi - lo
        per = np.broadcast_to(np.asarray(box.get("periodic", True), bool), (3,)).copy()
    else:
        lo = np.zeros(3)
        L = np.broadcast_to(np.asarray(box, float), (3,)).astype(float)
        per = np.ones(3, bool)
    if L.shape != (3,) or np.any(~(L > 0)):
        raise AgglomerateError(f"box lengths must be 3 positive numbers, got {L}")
    if x.ndim != 2 or x.shape[1] != 3:
        raise AgglomerateError(f"positions must be an (n, 3) array, got shape {x.shape}")
    return lo, L, per


def _min_image(d, L, per):
    d = d.copy()
    d[:, per] -= L[per] * np.round(d[:, per] / L[per])
    return d


def contact_pairs(x, radius, box, gap=0.0):
    """Index pairs (i < j) whose surface gap |x_j - x_i| - R_i - R_j is <= ``gap`` (minimum image).

    ``gap`` a number (length) or an array per particle (the pair uses the mean of its two values,
    e.g. half-bridge rupture distances)."""
    x = np.asarray(x, float)
    r = np.broadcast_to(np.asarray(radius, float), (x.shape[0],))
    lo, L, per = _box(box, x)
    g = np.broadcast_to(np.asarray(gap, float), (x.shape[0],))
    if np.any(r <= 0) or np.any(~np.isfinite(g)) or np.any(g < 0):
        raise AgglomerateError("radii must be > 0 and gap >= 0 (finite)")
    if x.shape[0] < 2:
        return np.zeros((0, 2), int)
    cut = 2.0 * r.max() + g.max()
    if np.any(per & (cut >= 0.5 * L)):
        raise AgglomerateError(f"box {L} too small: periodic lengths must exceed 2 x the largest bond ({cut:g})")
    u, boxsize = _tree_coords(x, lo, L, per, cut)
    tree = cKDTree(u, boxsize=boxsize)
    p = tree.query_pairs(cut, output_type="ndarray")
    if p.size == 0:
        return np.zeros((0, 2), int)
    d = _min_image(u[p[:, 1]] - u[p[:, 0]], L, per)
    dist = np.sqrt((d * d).sum(axis=1))
    keep = dist - r[p[:, 0]] - r[p[:, 1]] <= 0.5 * (g[p[:, 0]] + g[p[:, 1]])
    p = np.sort(p[keep], axis=1)
    return p[np.lexsort((p[:, 1], p[:, 0]))]


def _tree_coords(x, lo, L, per, cut):
    """Coordinates and cKDTree boxsize: periodic axes wrapped into [0, L); an open axis shifted to
    start at 0 and given a period longer than its span plus twice the cutoff (no pair is joined
    through it)."""
    u = x - lo
    u[:, per] = np.mod(u[:, per], L[per])
    u[:, per] = np.where(u[:, per] >= L[per], 0.0, u[:, per])   # mod may round up to L
    u[:, ~per] -= u[:, ~per].min(axis=0)
    span = u.max(axis=0)
    return u, np.where(per, L, 2.0 * (span + cut) + L)


def _pairs_from_input(pairs, n, ids):
    p = np.asarray(pairs)
    if p.size == 0:
        return np.zeros((0, 2), int)
    if p.ndim != 2 or p.shape[1] != 2:
        raise AgglomerateError(f"pairs must be an (m, 2) array, got shape {p.shape}")
    if ids is not None:
        ids = np.asarray(ids)
        order = np.argsort(ids)
        pos = np.searchsorted(ids, p, sorter=order)
        pos = np.clip(pos, 0, n - 1)
        idx = order[pos]
        if np.any(ids[idx] != p):
            bad = p[ids[idx] != p][0]
            raise AgglomerateError(f"pairs: tag {bad} is not among the particle ids")
        p = idx
    p = p.astype(int)
    if np.any(p < 0) or np.any(p >= n):
        raise AgglomerateError(f"pairs: indices must be in [0, {n - 1}]")
    p = p[p[:, 0] != p[:, 1]]
    p = np.unique(np.sort(p, axis=1), axis=0)
    return p


def find(x, radius, box, pairs=None, ids=None, gap=None) -> Agglomerates:
    """Agglomerates of the particles at positions ``x`` (n x 3), radii ``radius`` (n or scalar).

    ``box``: three lengths (fully periodic, origin 0) or ``{'lo': (3,), 'hi': (3,), 'periodic':
    bool or (3,)}``. Bonds: ``pairs`` (m x 2; particle indices, or atom tags when ``ids`` gives
    the tag of each particle), or, if ``pairs`` is None, every pair with surface gap <= ``gap``
    (default 0: touching). Both may be given: their union is used.
    """
    x = np.asarray(x, float)
    n = x.shape[0] if x.ndim == 2 else 0
    lo, L, per = _box(box, x)
    bonds = []
    if pairs is not None:
        bonds.append(_pairs_from_input(pairs, n, ids))
    if pairs is None or gap is not None:
        bonds.append(contact_pairs(x, radius, box, 0.0 if gap is None else gap))
    b = np.unique(np.concatenate(bonds), axis=0) if bonds and sum(len(q) for q in bonds) else np.zeros((0, 2), int)
    if b.size:
        d = _min_image(x[b[:, 1]] - x[b[:, 0]], L, per)
        if np.any(np.abs(d[:, per]) >= 0.5 * L[per] * (1 - 1e-12)):
            raise AgglomerateError("a bond is longer than half the box along a periodic axis: minimum image ambiguous")
    else:
        d = np.zeros((0, 3))
    g = sparse.coo_matrix((np.ones(len(b)), (b[:, 0], b[:, 1])), shape=(n, n)).tocsr() if n else None
    if n == 0:
        return Agglomerates(np.zeros(0, int), np.zeros(0, int), np.zeros(0, bool), np.zeros(0, int), b)
    nc, lab = csgraph.connected_components(g, directed=False)
    sizes = np.bincount(lab, minlength=nc)
    # relabel by decreasing size (ties: by smallest particle index, for determinism)
    first = np.full(nc, n)
    np.minimum.at(first, lab, np.arange(n))
    order = np.lexsort((first, -sizes))
    rank = np.empty(nc, int)
    rank[order] = np.arange(nc)
    lab = rank[lab]
    sizes = sizes[order]
    spans, dims, wind = _percolation(n, lab, sizes, b, d, L, per)
    return Agglomerates(labels=lab, sizes=sizes, spans=spans, span_dim=dims, bonds=b, windings=wind)


def _percolation(n, lab, sizes, b, d, L, per):
    nc = sizes.size
    spans = np.zeros(nc, bool)
    dims = np.zeros(nc, int)
    wind: dict = {}
    if b.size == 0 or not np.any(per):
        return spans, dims, wind
    nb = np.bincount(lab[b[:, 0]], minlength=nc)
    loops = np.flatnonzero(nb >= sizes)           # a cluster with a loop (a tree cannot wrap)
    if loops.size == 0:
        return spans, dims, wind
    u = _unwrap(n, lab, loops, b, d)
    # winding of every bond of those clusters: (u_i + d_ij - u_j) / L on the periodic axes
    m = np.isin(lab[b[:, 0]], loops)
    w = u[b[m, 0]] + d[m] - u[b[m, 1]]
    w[:, ~per] = 0.0
    w[:, per] /= L[per]
    wi = np.rint(w).astype(int)
    nzb = np.any(wi != 0, axis=1)
    cl = lab[b[m, 0]][nzb]
    wi = wi[nzb]
    for c in np.unique(cl):
        nz = np.unique(wi[cl == c], axis=0)
        spans[c] = True
        dims[c] = int(np.linalg.matrix_rank(nz.astype(float)))
        wind[int(c)] = nz
    return spans, dims, wind


def _unwrap(n, lab, clusters, b, d):
    """Positions of the particles of ``clusters`` relative to one particle of their cluster, summed
    along a breadth-first spanning tree of the bonds (minimum-image vectors d). One BFS from a
    virtual root joined to the first particle of every cluster; the sums of the bond vectors up
    the tree by pointer jumping (log2 of the tree depth vectorised passes)."""
    first = np.full(lab.max() + 1, n)
    np.minimum.at(first, lab, np.arange(n))
    roots = first[clusters]
    root = n                                          # the virtual root
    rows = np.concatenate([b[:, 0], b[:, 1], np.full(roots.size, root)])
    cols = np.concatenate([b[:, 1], b[:, 0], roots])
    vec = np.concatenate([d, -d, np.zeros((roots.size, 3))])
    key = rows.astype(np.int64) * (n + 1) + cols
    srt = np.argsort(key)
    key, vec = key[srt], vec[srt]
    adj = sparse.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n + 1, n + 1))
    order, pred = csgraph.breadth_first_order(adj, root, directed=True, return_predecessors=True)
    anc = np.full(n + 1, root)
    rel = np.zeros((n + 1, 3))
    child = order[1:]
    anc[child] = pred[child]
    rel[child] = vec[np.searchsorted(key, pred[child].astype(np.int64) * (n + 1) + child)]
    while np.any(anc[child] != root):                 # rel: vector from anc to the node
        rel = rel + rel[anc]
        anc = anc[anc]
    return rel[:n]


def bridge_pairs(lmp, fix_id: str = "wb") -> tuple[np.ndarray, np.ndarray]:
    """The liquid bridges of fix wet/bridge in a running :class:`wetbridge.dem.runner.Liggghts`:
    ((m, 2) atom tags, tag_i < tag_j; (m,) bridge volumes V_b), this process's share (serial: all).
    Feed the tags to :func:`find` with ``ids=lmp.atom_array('id')``."""
    import ctypes

    from ..dem.runner import DemError, _libs

    _, wb = _libs()
    f = wb.wetbridge_bridge_pairs
    f.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double),
                  ctypes.c_int]
    f.restype = ctypes.c_int
    n = f(lmp.ptr, fix_id.encode(), None, None, 0)
    if n < 0:
        raise DemError(f"no fix wet/bridge with id {fix_id!r}")
    tags = np.zeros(2 * max(n, 1), dtype=np.intc)
    vol = np.zeros(max(n, 1))
    f(lmp.ptr, fix_id.encode(), tags.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
      vol.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n)
    return tags[:2 * n].reshape(n, 2).astype(int), vol[:n]


def timeline(snapshots) -> "pd.DataFrame":
    """One row of :meth:`Agglomerates.summary` per snapshot; ``snapshots``: iterable of (t, Agglomerates)."""
    import pandas as pd

    return pd.DataFrame([dict(t=float(t), **a.summary()) for t, a in snapshots])
