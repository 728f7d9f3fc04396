"""Manifold -> trimesh / binary STL (pure, deterministic: fixed header, no timestamps), and
:func:`read_stl`: a user's STL file read with a clear error for a truncated or unreadable
one."""

from __future__ import annotations

import io
import struct
import warnings
from pathlib import Path

import manifold3d as m3d
import numpy as np
import trimesh

from pipeline.core.errors import GeometryError

STL_HEADER = b"pdw parts binary STL (mm)".ljust(80, b" ")
# Binary STL layout: an 80-byte header, a uint32 triangle count, 50 bytes per triangle
# (normal, three vertices as float32, a uint16 attribute).
BINARY_HEADER_BYTES = 80
BINARY_PREFIX_BYTES = BINARY_HEADER_BYTES + 4
BINARY_TRIANGLE_BYTES = 50


def mesh_arrays(solid: m3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) float64 mm and triangles (m, 3) int64 of ``solid`` (CCW outward)."""
    mesh = solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return verts, faces


def to_trimesh(solid: m3d.Manifold) -> trimesh.Trimesh:
    """``solid`` as a trimesh.Trimesh (mm, same frame), not merged or reordered."""
    v, f = mesh_arrays(solid)
    return trimesh.Trimesh(vertices=v, faces=f, process=False)


# one facet of a binary STL: its normal, three vertices (float32) and a uint16 attribute
STL_FACET = np.dtype([("n", "<f4", (3,)), ("v", "<f4", (9,)), ("a", "<u2")])


def triangles_stl_bytes(tri: np.ndarray, header: bytes = STL_HEADER) -> bytes:
    """Binary STL of triangles, shape (m, 3, 3) [mm]: the fixed 80-byte ``header``, float32
    unit facet normals (zero for a degenerate facet) and vertices."""
    tri = np.asarray(tri, dtype=np.float64).reshape(-1, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    rec = np.zeros(len(tri), dtype=STL_FACET)
    rec["n"] = n
    rec["v"] = tri.reshape(-1, 9)
    return header.ljust(BINARY_HEADER_BYTES, b" ")[:BINARY_HEADER_BYTES] \
        + struct.pack("<I", len(tri)) + rec.tobytes()


def stl_bytes(solid: m3d.Manifold) -> bytes:
    """Binary STL of ``solid`` (mm): fixed 80-byte header, float32 facet normals and vertices."""
    v, f = mesh_arrays(solid)
    return triangles_stl_bytes(v[f])


def binary_stl_problem(data: bytes) -> str | None:
    """Why ``data`` is not a complete binary STL (short, or its size disagrees with the
    triangle count of its header), or None when its size is exactly right."""
    if len(data) < BINARY_PREFIX_BYTES:
        return (f"{len(data)} bytes, shorter than the {BINARY_PREFIX_BYTES}-byte header of "
                "a binary STL")
    count = struct.unpack_from("<I", data, BINARY_HEADER_BYTES)[0]
    expected = BINARY_PREFIX_BYTES + BINARY_TRIANGLE_BYTES * count
    if len(data) == expected:
        return None
    what = "truncated" if len(data) < expected else "longer than its triangles"
    return (f"{what}: {len(data)} bytes, but its header declares {count} triangles "
            f"({expected} bytes)")


def read_stl(path: Path | str) -> trimesh.Trimesh:
    """The triangle mesh of the STL file ``path`` (binary or ASCII), merged (``process``).

    Raises
    ------
    GeometryError
        naming the file: missing, truncated (a binary STL whose size disagrees with its
        triangle count), neither binary nor ASCII STL, unparsable, or without triangles.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise GeometryError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    binary_problem = binary_stl_problem(data)
    if binary_problem is not None:
        # an ASCII STL starts with "solid" and is plain text; anything else is a broken
        # binary one (a binary header may also start with "solid", hence the text test)
        try:
            text_ok = data.lstrip()[:5].lower() == b"solid" and bool(data.decode("ascii"))
        except UnicodeDecodeError:
            text_ok = False
        if not text_ok:
            raise GeometryError(f"{path}: not a readable STL: as a binary STL it is "
                                f"{binary_problem}; it is not ASCII STL text either")
    try:
        # trimesh warns (RuntimeWarning) on degenerate facets of a user's mesh; the
        # checks after reading report what matters, so the warnings are not shown
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mesh = trimesh.load_mesh(io.BytesIO(data), file_type="stl", process=True)
    except ImportError as exc:  # an optional module of trimesh's fallback readers
        raise GeometryError(f"{path}: not a readable STL (trimesh could not parse it; "
                            f"its fallback reader needs {exc.name or 'a missing module'})"
                            ) from None
    except Exception as exc:  # trimesh raises assorted types on malformed files
        raise GeometryError(f"{path}: not a readable STL ({type(exc).__name__}: {exc})"
                            ) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise GeometryError(f"{path}: no triangles")
    if not np.isfinite(mesh.vertices).all():
        raise GeometryError(f"{path}: vertex coordinates that are not finite numbers")
    return mesh
