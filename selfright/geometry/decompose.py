"""Approximate convex decomposition of a part's mesh by CoACD, cached by mesh hash (docs/robots.md).

MuJoCo collides a mesh geom through its convex hull, so a thin curved shell (a wing, a
U-channel) collides as the solid its hull fills. ``collision = "decompose"`` replaces the hull
by the convex pieces of CoACD (Wei et al. 2022, "Approximate convex decomposition for 3D
meshes with collision-aware concavity and tree search"; the ``coacd`` package of the
``decompose`` extra), each one MuJoCo mesh geom. A decomposition takes seconds to minutes, so
the pieces are kept in :func:`cache_folder` under the SHA-256 of the mesh's vertices, faces and
the CoACD parameters: the same mesh with the same parameters is decomposed once per machine.
"""

from __future__ import annotations

import hashlib
import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from selfright.atomic import write_atomic
from selfright.errors import InputError, check_positive_int, check_range

EXTRA = "decompose"
"""The optional extra that installs CoACD: ``pip install 'selfright[decompose]'``."""


@dataclass(frozen=True)
class DecomposeOptions:
    """CoACD's parameters for one part (the part's ``decompose`` table, docs/robots.md).

    Attributes
    ----------
    threshold : float
        Concavity threshold, relative to the mesh's size (CoACD's ``threshold``): smaller gives
        more, tighter pieces; in [0.01, 1].
    max_pieces : int
        Most convex pieces (CoACD's ``max_convex_hull``; pieces beyond it are merged).
    resolution : int
        Samples of the surface that measure the concavity (CoACD's ``resolution``).
    """

    threshold: float = 0.05
    max_pieces: int = 16
    resolution: int = 2000

    def __post_init__(self) -> None:
        check_range("decompose.threshold", self.threshold, 0.01, 1.0)
        check_positive_int("decompose.max_pieces", self.max_pieces, lo=1, hi=256)
        check_positive_int("decompose.resolution", self.resolution, lo=100, hi=100_000)


def cache_folder() -> Path:
    """The folder of cached decompositions: ``$XDG_CACHE_HOME/selfright/decompose``.

    ``XDG_CACHE_HOME`` defaults to ``~/.cache``. Each file is ``<sha256>.npz``; deleting the
    folder only costs the decompositions' time again.
    """
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "selfright" / "decompose"


def mesh_key(vertices: np.ndarray, faces: np.ndarray, options: DecomposeOptions) -> str:
    """SHA-256 (hex) of a mesh's vertices (float64), faces (int64) and the CoACD parameters.

    Parameters
    ----------
    vertices : ndarray, shape (n, 3)
        m.
    faces : ndarray, shape (k, 3)
        Vertex indices of the triangles.
    options : DecomposeOptions
    """
    import coacd

    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    version = getattr(coacd, "__version__", "1")
    h.update(f"{options.threshold!r} {options.max_pieces} {options.resolution} {version}".encode())
    return h.hexdigest()


def convex_pieces(
    vertices: np.ndarray, faces: np.ndarray, options: DecomposeOptions, *, key: str
) -> tuple[np.ndarray, ...]:
    """The convex pieces of a closed triangle mesh, from the cache or from CoACD.

    Parameters
    ----------
    vertices : ndarray, shape (n, 3)
        The mesh's vertices (m).
    faces : ndarray, shape (k, 3)
        Its triangles (vertex indices).
    options : DecomposeOptions
    key : str
        The input key that asked for it (``part 'wing' collision``), named by every error.

    Returns
    -------
    tuple of ndarray, each shape (m_i, 3)
        Each piece's vertices (m), in CoACD's order; MuJoCo collides with their hulls.
    """
    try:
        import coacd
    except ImportError:
        raise InputError(
            f"{key} = 'decompose' needs CoACD: pip install 'selfright[{EXTRA}]'"
        ) from None
    _check_solid(vertices, faces, key)
    path = cache_folder() / f"{mesh_key(vertices, faces, options)}.npz"
    if path.exists():
        with np.load(path, allow_pickle=False) as saved:
            return _split(saved["vertices"], saved["counts"])
    coacd.set_log_level("error")
    try:
        pieces = coacd.run_coacd(
            coacd.Mesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64)),
            threshold=options.threshold,
            max_convex_hull=options.max_pieces,
            resolution=options.resolution,
            seed=0,
        )
    except Exception as exc:  # CoACD raises plain RuntimeErrors from its C++ core
        raise InputError(f"{key}: CoACD cannot decompose the mesh ({exc})") from None
    out = tuple(np.asarray(v, dtype=float) for v, _ in pieces if len(v) >= 4)
    if not out:
        raise InputError(f"{key}: CoACD cannot decompose the mesh (it gave no convex piece)")
    buffer = io.BytesIO()
    counts = np.array([len(v) for v in out])
    np.savez(buffer, vertices=np.vstack(out), counts=counts)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, buffer.getvalue())
    return out


def _check_solid(vertices: np.ndarray, faces: np.ndarray, key: str) -> None:
    """Refuse what CoACD cannot decompose (an empty mesh aborts its C++ core): fewer than 4
    triangles, indices out of range, or vertices on one plane (a sheet encloses no solid)."""
    v, f = np.asarray(vertices, dtype=float), np.asarray(faces)
    if len(f) < 4 or f.ndim != 2 or f.shape[1] != 3 or f.min() < 0 or f.max() >= len(v):
        raise InputError(
            f"{key}: CoACD cannot decompose the mesh (it needs a closed triangle mesh)"
        )
    if np.linalg.matrix_rank(v - v.mean(axis=0), tol=1e-9 * float(np.ptp(v))) < 3:
        raise InputError(
            f"{key}: CoACD cannot decompose the mesh (its vertices lie on one plane or line; "
            'use collision = "hull" or "none")'
        )


def _split(vertices: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, ...]:
    edges = np.cumsum(counts)[:-1]
    return tuple(np.array(v, dtype=float) for v in np.split(vertices, edges))
