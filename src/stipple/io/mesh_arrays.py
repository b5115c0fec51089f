"""Mesh arrays made ready to draw in float32 and uint32, in passes over bounded chunks.

A scan of tens of millions of triangles is worth its raw arrays a few times over in memory at
most: nothing here makes a float64 copy of the vertices or a per-triangle array of floats for
the whole mesh. Every pass walks ``CHUNK`` rows at a time, so the temporaries are a few tens of
megabytes whatever the mesh's size, and what is kept is float32 positions and normals and
uint32 indices, as the GPU takes them.
"""

from __future__ import annotations

import math
from typing import Callable, Iterator

import numpy as np

# Rows (vertices or triangles) per step of a chunked pass: small enough that a step's dozens
# of temporaries stay in the CPU's cache (twice as fast as steps of a million rows).
CHUNK = 1 << 16
GATHER_CHUNK = 1 << 20  # rows per step of the passes that only move data
# Corner angles below this (radians) mark a degenerate triangle, which weighs nothing in a
# smooth normal (as trimesh's angle-weighted normals do).
DEGENERATE_ANGLE = 1e-8

Report = Callable[[float], None] | None  # told the fraction of a pass done


def spans(count: int, size: int = CHUNK) -> Iterator[slice]:
    for start in range(0, count, size):
        yield slice(start, min(start + size, count))


def all_finite(vertices: np.ndarray) -> int:
    """How many vertices have a NaN or infinite coordinate."""
    bad = 0
    for rows in spans(len(vertices)):
        part = vertices[rows]
        if part.dtype.kind == "f":
            bad += int((~np.isfinite(part)).any(axis=1).sum())
    return bad


def referenced(indices: np.ndarray, vertex_count: int) -> np.ndarray:
    """A mask of the vertices some triangle uses (a scatter, not a sort)."""
    used = np.zeros(vertex_count, dtype=bool)
    for rows in spans(len(indices)):
        used[indices[rows].ravel()] = True
    return used


def bounds(vertices: np.ndarray, used: np.ndarray | None = None) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """The box (float64 low and high corners) around the vertices ``used`` marks."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for rows in spans(len(vertices)):
        part = vertices[rows]
        if used is not None and not used[rows].all():
            part = part[used[rows]]
        if len(part) == 0:
            continue
        # column by column: a reduction over axis 0 of an (n, 3) array runs three times
        # slower than three strided ones
        for axis in range(3):
            column = part[:, axis]
            lo[axis] = min(lo[axis], float(column.min()))
            hi[axis] = max(hi[axis], float(column.max()))
    return lo, hi


def to_unit_cube(vertices: np.ndarray, lo: np.ndarray, extent: float,
                 used: np.ndarray | None = None) -> np.ndarray:
    """float32 positions ``(v - lo) / extent``, computed in the input's precision a chunk at a
    time (float64 input keeps its precision up to the subtraction); ``used`` keeps only those
    vertices."""
    count = len(vertices) if used is None else int(used.sum())
    out = np.empty((count, 3), dtype=np.float32)
    at = 0
    precision = np.float64 if vertices.dtype.itemsize > 4 else np.float32
    for rows in spans(len(vertices)):
        part = vertices[rows]
        if used is not None:
            part = part[used[rows]]
        part = part.astype(precision, copy=True)
        part -= lo.astype(precision)
        part /= precision(extent)
        out[at:at + len(part)] = part
        at += len(part)
    return out


def compact(indices: np.ndarray, used: np.ndarray) -> np.ndarray:
    """``indices`` renumbered for the vertices ``used`` keeps, as uint32."""
    new_index = np.cumsum(used, dtype=np.int64).astype(np.uint32) - np.uint32(1)
    out = np.empty(indices.shape, dtype=np.uint32)
    for rows in spans(len(indices)):
        out[rows] = new_index[indices[rows]]
    return out


def as_indices(faces: np.ndarray) -> np.ndarray:
    """Faces as C-contiguous uint32 without a copy where they already are 32-bit and
    non-negative (the caller has checked the range)."""
    if faces.dtype in (np.uint32, np.int32) and faces.flags.c_contiguous:
        return faces.view(np.uint32)
    out = np.empty(faces.shape, dtype=np.uint32)
    for rows in spans(len(faces)):
        out[rows] = faces[rows]
    return out


def _packed_keys(positions: np.ndarray, index_bits: int) -> np.ndarray:
    """Per position, a 64-bit hash of its float32 bits (-0.0 read as 0.0) in the high bits and
    its own index in the low ``index_bits``: sorting these sorts by hash, then by index, with
    no separate argsort (a plain sort of integers is four times faster)."""
    bits = np.ascontiguousarray(positions, dtype=np.float32).view(np.uint32)
    keys = np.empty(len(positions), dtype=np.uint64)
    shift = np.uint64(index_bits)
    for rows in spans(len(positions), 1 << 18):
        part = bits[rows].astype(np.uint64)
        part[part == 0x80000000] = 0
        key = part[:, 0] * np.uint64(0x9E3779B97F4A7C15)
        key ^= part[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
        key ^= part[:, 2] * np.uint64(0x165667B19E3779F9)
        key ^= key >> np.uint64(29)  # mix the high bits into the ones kept
        key *= np.uint64(0xBF58476D1CE4E5B9)
        key >>= shift
        key <<= shift
        key |= np.arange(rows.start, rows.stop, dtype=np.uint64)
        keys[rows] = key
    return keys


def _same_position(positions: np.ndarray, order: np.ndarray, same: np.ndarray) -> None:
    """``same[i] &=`` whether ``order[i]`` and ``order[i + 1]`` are at the same position,
    one axis at a time (gathers of single floats; -0.0 equals 0.0)."""
    for rows in spans(len(same), GATHER_CHUNK):
        members = order[rows.start:rows.stop + 1]
        for axis in range(3):
            coordinate = positions[members, axis]
            same[rows] &= coordinate[1:] == coordinate[:-1]


def merge_duplicates(positions: np.ndarray, indices: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices at exactly the same position joined into one (an STL file stores every
    triangle's corners on their own; smooth normals need them shared). Returns the merged
    positions, in the order of their first use, and the renumbered indices; None where no two
    vertices coincide.

    One sort of (hash, index) integers groups equal positions; the positions themselves are
    then compared, so a hash collision never joins two different points. The passes over the
    sorted arrays go a chunk at a time into arrays made once: on a virtual machine a fresh
    array of a few hundred megabytes costs more in page faults than the arithmetic on it."""
    count = len(positions)
    if count < 2:
        return None
    index_bits = max(1, (count - 1).bit_length())
    packed = _packed_keys(positions, index_bits)
    packed.sort()
    mask = np.uint64((1 << index_bits) - 1)
    shift = np.uint64(index_bits)
    order = np.empty(count, dtype=np.int64)
    same = np.empty(count - 1, dtype=bool)
    for rows in spans(count, GATHER_CHUNK):
        np.bitwise_and(packed[rows], mask, out=order[rows].view(np.uint64))
        packed[rows] >>= shift  # the hashes, sorted
    for rows in spans(count - 1, GATHER_CHUNK):
        np.equal(packed[rows.start + 1:rows.stop + 1], packed[rows], out=same[rows])
    if not same.any():
        return None
    same_hash = same.copy()
    _same_position(positions, order, same)
    collided = np.flatnonzero(same_hash & ~same)
    del same_hash
    if len(collided):
        _sort_collisions(positions, order, packed, collided, same)
    del packed, collided
    if not same.any():
        return None
    # group of each sorted entry: how many group starts come before it
    starts = np.flatnonzero(~same) + 1
    del same
    group_dtype = np.int64 if count >= 1 << 31 else np.int32
    lengths = np.diff(np.concatenate([[0], starts, [count]]))
    group = np.repeat(np.arange(len(starts) + 1, dtype=group_dtype), lengths)
    del lengths
    # a group's first member (in sorted order) has its lowest index: the merged vertices keep
    # the order in which the file first uses them, kind to the vertex cache
    representative = np.concatenate([[order[0]], order[starts]])
    del starts
    kept = np.zeros(count, dtype=bool)
    kept[representative] = True
    new_id = np.empty(len(representative), dtype=np.uint32)
    new_id[np.argsort(representative)] = np.arange(len(representative), dtype=np.uint32)
    del representative
    vertex_map = np.empty(count, dtype=np.uint32)
    for rows in spans(count, GATHER_CHUNK):
        vertex_map[order[rows]] = new_id[group[rows]]
    del order, group, new_id
    merged = positions[kept]
    del kept
    if _is_soup(indices):
        return merged, vertex_map.reshape(indices.shape)
    out = np.empty(indices.shape, dtype=np.uint32)
    for rows in spans(len(indices)):
        out[rows] = vertex_map[indices[rows]]
    return merged, out


def _sort_collisions(positions: np.ndarray, order: np.ndarray, hashes: np.ndarray,
                     collided: np.ndarray, same: np.ndarray) -> None:
    """Where different positions share a hash (rare: tens in a scan's millions), re-sort that
    run of equal hashes by the positions themselves, then by index, so equal ones end up next
    to each other, and redo ``same`` there."""
    done_until = -1
    for at in collided:
        if at < done_until:
            continue
        start = at
        while start > 0 and hashes[start - 1] == hashes[at]:
            start -= 1
        end = at + 1
        while end < len(hashes) and hashes[end] == hashes[at]:
            end += 1
        members = order[start:end].copy()
        bits = np.ascontiguousarray(positions[members], dtype=np.float32).view(np.uint32)
        bits = np.where(bits == 0x80000000, np.uint32(0), bits)
        members = members[np.lexsort((members, bits[:, 0], bits[:, 1], bits[:, 2]))]
        order[start:end] = members
        if end - start > 1:
            run = np.ones(end - start - 1, dtype=bool)
            _same_position(positions, members, run)
            same[start:end - 1] = run
        done_until = end


def _is_soup(indices: np.ndarray) -> bool:
    """Whether triangle k is vertices 3k, 3k + 1, 3k + 2 (corners stored per triangle)."""
    flat = indices.reshape(-1)
    for rows in spans(len(flat), 1 << 20):
        if not np.array_equal(flat[rows], np.arange(rows.start, rows.stop, dtype=flat.dtype)):
            return False
    return True


def _corner_weights(x: np.ndarray, y: np.ndarray, z: np.ndarray, tri: np.ndarray):
    """For a chunk of triangles, over the coordinates ``x, y, z`` of the vertices (one
    contiguous float32 array per axis, so every step is a plain vector operation): the face
    normal (unnormalised, as three arrays), its length, and the angle at each corner, zero for
    every corner of a degenerate triangle."""
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    x0, y0, z0 = x[i0], y[i0], z[i0]
    ax, ay, az = x[i1] - x0, y[i1] - y0, z[i1] - z0  # edge 0 -> 1
    bx, by, bz = x[i2] - x0, y[i2] - y0, z[i2] - z0  # edge 0 -> 2
    del x0, y0, z0
    nx = ay * bz - az * by
    ny = az * bx - ax * bz
    nz = ax * by - ay * bx
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    cx, cy, cz = bx - ax, by - ay, bz - az  # edge 1 -> 2
    la = ax * ax + ay * ay + az * az
    lb = bx * bx + by * by + bz * bz
    lc = cx * cx + cy * cy + cz * cz
    with np.errstate(invalid="ignore", divide="ignore"):
        cos0 = (ax * bx + ay * by + az * bz) / np.sqrt(la * lb)
        cos1 = -(ax * cx + ay * cy + az * cz) / np.sqrt(la * lc)
        angle0 = np.arccos(np.clip(cos0, -1, 1))
        angle1 = np.arccos(np.clip(cos1, -1, 1))
    angle2 = np.float32(math.pi) - angle0 - angle1
    degenerate = ~((angle0 >= DEGENERATE_ANGLE) & (angle1 >= DEGENERATE_ANGLE)
                   & (angle2 >= DEGENERATE_ANGLE))
    for angle in (angle0, angle1, angle2):
        angle[degenerate] = 0.0
    return (nx, ny, nz), length, (angle0, angle1, angle2)


def smooth_normals(positions: np.ndarray, indices: np.ndarray,
                   report: Report = None) -> tuple[np.ndarray, bool]:
    """Angle-weighted vertex normals (each face's unit normal weighted by the corner's angle,
    Thürrner and Wüthrich 1998, as trimesh computes them), float32 and unit length (zero for
    a vertex of degenerate triangles only), and whether any triangle has an area."""
    count = len(positions)
    x, y, z = (np.ascontiguousarray(positions[:, axis]) for axis in range(3))
    summed = np.zeros((3, count), dtype=np.float32)  # one contiguous row per axis: add.at
    any_area = False
    total = max(len(indices), 1)
    for rows in spans(len(indices)):
        tri = indices[rows]
        normal, length, angles = _corner_weights(x, y, z, tri)
        valid = length > 0
        any_area = any_area or bool(valid.any())
        inverse = np.divide(1.0, length, out=np.zeros_like(length), where=valid)
        weights = np.stack(angles, axis=1)  # (n, 3), the corners in the order of tri's rows
        corners = tri.reshape(-1)
        for axis in range(3):
            np.add.at(summed[axis], corners, (weights * (normal[axis] * inverse)[:, None]
                                              ).reshape(-1))
        if report is not None:
            report(rows.stop / total)
    # thin triangles with a normal but no angle weigh equally at vertices nothing else weighs
    lonely = (summed == 0).all(axis=0)
    if lonely.any():
        for rows in spans(len(indices)):
            tri = indices[rows]
            normal, length, _angles = _corner_weights(x, y, z, tri)
            inverse = np.divide(1.0, length, out=np.zeros_like(length), where=length > 0)
            for corner in range(3):
                at = lonely[tri[:, corner]]
                for axis in range(3):
                    np.add.at(summed[axis], tri[at, corner], (normal[axis] * inverse)[at])
    del x, y, z
    normals = np.ascontiguousarray(summed.T)
    del summed
    normalise(normals)
    return normals, any_area


def has_area(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Whether any triangle has an area (stops at the first chunk that has one)."""
    for rows in spans(len(indices)):
        tri = indices[rows]
        p0 = positions[tri[:, 0]]
        normal = np.cross(positions[tri[:, 1]] - p0, positions[tri[:, 2]] - p0)
        if np.einsum("ij,ij->i", normal, normal).max() > 0:
            return True
    return False


def normalise(vectors: np.ndarray) -> np.ndarray:
    """Scale float32 (N, 3) vectors to unit length in place (zero and non-finite ones become
    zero)."""
    for rows in spans(len(vectors)):
        part = vectors[rows]
        part[~np.isfinite(part)] = 0.0
        length = np.sqrt(np.einsum("ij,ij->i", part, part))
        part /= np.where(length > 0, length, 1.0)[:, None]
    return vectors


def bounding_sphere(positions: np.ndarray) -> tuple[np.ndarray, float]:
    """A tight sphere about the box centre: tighter than half the box diagonal, and stable."""
    lo, hi = bounds(positions)
    centre = (lo + hi) / 2
    radius_sq = 0.0
    for rows in spans(len(positions)):
        offset = positions[rows] - centre.astype(np.float32)
        radius_sq = max(radius_sq, float(np.einsum("ij,ij->i", offset, offset).max()))
    return centre, max(math.sqrt(radius_sq), 1e-6)


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Unit face normals, float32 (zero for degenerate triangles)."""
    out = np.empty((len(indices), 3), dtype=np.float32)
    for rows in spans(len(indices)):
        tri = indices[rows]
        p0, p1, p2 = (positions[tri[:, k]] for k in range(3))
        out[rows] = np.cross(p1 - p0, p2 - p0)
    return normalise(out)


# Meshes up to this many triangles are checked for a closed, outward surface (``encloses``), in
# about a quarter of a second a million triangles on two cores; a larger mesh is drawn
# two-sided.
ENCLOSES_MAX_TRIANGLES = 2_000_000


def _mix(keys: np.ndarray, salt: int) -> np.ndarray:
    """A 64-bit mix of uint64 ``keys`` (splitmix64's finaliser), one function per ``salt``."""
    z = keys + np.uint64(salt)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def _edges_pair_up(indices: np.ndarray, vertices: int) -> bool:
    """Whether the edges (tail, head) and the edges turned round are the same multiset, to two
    independent 64-bit hash sums (which wrap): chunk by chunk, in no more memory than a chunk
    takes. Two different multisets of edges agree on both sums by chance alone, about once in
    2^128 meshes."""
    sums = np.zeros((2, 2), dtype=np.uint64)
    count = np.uint64(vertices)
    with np.errstate(over="ignore"):
        for rows in spans(len(indices)):
            corners = indices[rows].astype(np.uint64)
            following = corners[:, [1, 2, 0]]
            for which, keys in enumerate((corners * count + following,
                                          following * count + corners)):
                for k, salt in enumerate((0x9E3779B97F4A7C15, 0x632BE59BD9B4E019)):
                    sums[which, k] += _mix(keys, salt).sum(dtype=np.uint64)
    return bool(np.array_equal(sums[0], sums[1]))


def encloses(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Whether the triangles bound solids seen from outside: every edge is met as often in one
    direction as in the other (a closed surface, wound consistently; it may touch itself) and
    each connected piece encloses a positive volume (wound counter-clockwise seen from
    outside). Crossing such a surface from a face's front to its back always leads inwards,
    so from any point outside it a ray meets a front face first: back faces do not show (but
    where the surface passes through itself, at a few pixels) and a scene pass may cull them.
    False for meshes over ``ENCLOSES_MAX_TRIANGLES`` (not checked)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    count = len(indices)
    if count == 0 or count > ENCLOSES_MAX_TRIANGLES:
        return False
    if _is_soup(indices):  # corners stored per triangle (a flat-shaded mesh): join them
        merged = merge_duplicates(positions, indices)
        if merged is None:
            return False
        positions, indices = merged
    vertices = len(positions)
    if not _edges_pair_up(indices, vertices):
        return False  # open, or a flipped triangle: an edge met more often one way
    # The pieces: two edges of each triangle join its three corners.
    links = csr_matrix((np.ones(2 * count, dtype=np.int8),
                        (indices[:, :2].ravel(), indices[:, 1:].ravel())),
                       shape=(vertices, vertices))
    pieces, piece = connected_components(links, directed=True, connection="weak")
    del links
    volume = np.zeros(pieces)
    for rows in spans(count):
        part = indices[rows]
        p0, p1, p2 = (positions[part[:, k]].astype(np.float64) for k in range(3))
        volume += np.bincount(piece[part[:, 0]], np.einsum("ij,ij->i", p0, np.cross(p1, p2)),
                              minlength=pieces)
    # vertices no triangle uses are pieces of their own, with no volume
    used = np.unique(piece[indices[:, 0]])
    return bool(np.all(volume[used] > 0))
