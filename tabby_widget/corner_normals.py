"""Feature-aware corner normals of chosen faces, from the fans around their vertices.

:attr:`Surface.corner_normals <tabby_widget.surface.Surface.corner_normals>` computes a
normal per face corner for the whole mesh (0.5 s at 1M faces); a first placement reads
those of a few hundred faces. :class:`CornerNormals` computes the corners of the faces
asked for from the fans of faces around their vertices alone (found by walking the
face-to-face table around each vertex), with the whole-mesh computation's arithmetic in
its order: each vertex's sums add its faces in increasing face order, as the whole-mesh
``np.bincount`` over the corners does, so the values are the same bit for bit. A fan
that does not close, or holds fewer faces than meet at its vertex (a vertex where two
fans touch), makes it fall back to the whole-mesh computation.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

import numpy as np
import trimesh

if TYPE_CHECKING:
    from .surface import Surface

#: Faces a fan walk passes, at most (a vertex's valence bounds it).
_MAX_FAN = 256

#: Faces computed from their fans at once, at most (beyond this and an eighth of the
#: mesh, the whole mesh's corner normals are built instead: per face several times
#: cheaper, and the same values).
_MOST_LOCAL = 20_000


class CornerNormals:
    """Rows of :attr:`Surface.corner_normals` for the faces asked for, cached.

    Thread-safe: faces are computed under a lock and marked done after their values are
    written.
    """

    def __init__(self, surface: Surface) -> None:
        self._surface = surface
        m = len(surface.faces)
        self._out = np.zeros((m, 3, 3))  # pages untouched until written
        self._done = np.zeros(m, dtype=bool)
        self._lock = threading.Lock()

    def at(self, faces: np.ndarray) -> np.ndarray:
        """``(k, 3, 3)``: the corner normals of ``faces (k,) int``."""
        s = self._surface
        if "corner_normals" in s.__dict__:  # the whole mesh's are built: the same values
            return s.corner_normals[faces]
        faces = np.asarray(faces, dtype=np.int64)
        if not self._done[faces].all():
            with self._lock:
                need = np.unique(faces[~self._done[faces]])
                if len(need) > max(_MOST_LOCAL, len(s.faces) // 8):
                    # a whole pattern's faces: the whole mesh's bincounts are quicker
                    return s.corner_normals[faces]
                if len(need):
                    local = _local(s, need)
                    if local is None:  # a fan the walk cannot close: all of them
                        return s.corner_normals[faces]
                    self._out[need] = local
                    self._done[need] = True
        return self._out[faces]


def _local(s: Surface, need: np.ndarray) -> np.ndarray | None:
    """``(len(need), 3, 3)`` corner normals of the faces ``need`` (sorted, unique), as
    :attr:`Surface.corner_normals` computes them, or None where a fan is not whole."""
    from .surface import FEATURE_ANGLE, _corner_normals_pairwise

    faces, across = s.faces, s._across
    corners = faces[need].ravel()
    verts, first = np.unique(corners, return_index=True)
    fan = _fans(faces, across, verts, need[first // 3], first % 3)
    if fan is None:
        return None
    vid, ff, ii = fan  # sorted by vertex, then face
    if not np.array_equal(np.bincount(vid, minlength=len(verts)), s._valence[verts]):
        return None  # another fan meets at some vertex
    # the faces of the fans, numbered locally: their normals and corner angles
    fan_faces, local_face = np.unique(ff, return_inverse=True)
    fn = s.face_normals[fan_faces]
    angles = s.__dict__.get("face_angles")
    angles = (
        angles[fan_faces]
        if angles is not None
        else trimesh.triangles.angles(s.vertices[faces[fan_faces]])
    )
    # the whole-mesh arithmetic (Surface.corner_normals), restricted to these vertices
    fn3 = fn[local_face]
    weights = angles[local_face, ii].reshape(-1, 1) * fn3
    total: np.ndarray = np.column_stack(
        [np.bincount(vid, weights=weights[:, k], minlength=len(verts)) for k in range(3)]
    )
    length = np.sqrt((total * total).sum(axis=1))
    total /= np.maximum(length, 1e-300)[:, None]
    cos_mean = np.einsum("ij,ij->i", fn3, total[vid])
    rough = (cos_mean < np.cos(np.radians(FEATURE_ANGLE / 2.0 - 0.1))) | (length[vid] <= 0.0)
    bad = np.zeros(len(verts), dtype=bool)
    bad[vid[rough]] = True
    want = np.searchsorted(verts, corners)  # each asked corner's vertex, locally
    out = total[want]
    odd = np.flatnonzero(bad[want])
    if len(odd):
        # every incidence of the rough vertices, in the order the whole mesh passes them
        # (by vertex, then face): compared pair by pair
        inc = np.flatnonzero(bad[vid])
        normals = _corner_normals_pairwise(verts[vid[inc]], local_face[inc], ii[inc], fn, angles)
        key = vid[inc] * len(faces) + ff[inc]  # sorted, as the incidences are
        asked = want[odd] * len(faces) + np.repeat(need, 3)[odd]
        out[odd] = normals[np.searchsorted(key, asked)]
    return out.reshape(-1, 3, 3)


def _fans(
    faces: np.ndarray, across: np.ndarray, verts: np.ndarray, start: np.ndarray, corner: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Every incidence around ``verts (v,)``, walked from face ``start[k]`` (its corner
    ``corner[k]``) across the edges at the vertex, one face at a time, round to the start.

    Returns
    -------
    vid : (c,) int
      The local number (into ``verts``) of each incidence's vertex.
    face, corner : (c,) int
      The incidence: ``faces[face, corner] == verts[vid]``.
    Sorted by vertex, then face; None if a walk meets an open edge or does not close.
    """
    vids, fs, cs = [np.arange(len(verts))], [start], [corner]
    active = np.arange(len(verts))
    f, c = start.copy(), corner.copy()
    for _ in range(_MAX_FAN):
        # the edge from the vertex to the next corner is opposite corner c + 2: the face
        # across it holds the vertex too (a consistently wound, closed mesh)
        nxt = across[f[active], (c[active] + 2) % 3]
        if (nxt < 0).any():
            return None
        going = nxt != start[active]
        active, nxt = active[going], nxt[going]
        if len(active) == 0:
            break
        f[active] = nxt
        c[active] = np.argmax(faces[nxt] == verts[active, None], axis=1)
        vids.append(active.copy())
        fs.append(nxt)
        cs.append(c[active])
    else:
        return None
    vid, face, cor = np.concatenate(vids), np.concatenate(fs), np.concatenate(cs)
    order = np.lexsort((face, vid))
    return vid[order], face[order], cor[order]
