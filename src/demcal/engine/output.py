"""Snapshot writers: VTK point clouds for ParaView, compressed ``.npz`` arrays, ``.pvd`` series.

Every file is written to a temporary file in the target folder and renamed into place
(:func:`demcal.core.io.atomic_write`), so a killed run never leaves a truncated snapshot that
ParaView or a later analysis would trip over.

Why the VTK formats are written by hand: they are small, fully documented formats (VTK
"File Formats" guide), and the libraries that fit poorly here -- ``pyevtk`` only writes
``.vtu`` and appends its own extension to the path, which defeats the write-then-rename of the
atomic write; ``meshio`` has had no release since 2024-01 and models point clouds as mesh
cells -- would add a runtime dependency for about a hundred lines of code. The files were
checked against VTK's own readers (``vtkPolyDataReader``, ``vtkXMLPolyDataReader``) and
``tests/engine/test_output.py`` cross-checks with ``vtk``/``meshio`` where installed.

Two VTK flavours, chosen by the file suffix:

* ``.vtp`` -- XML PolyData, base64 binary (or ASCII) inline. Use this for time series: a
  ``.pvd`` collection (:func:`write_series_pvd`) can only reference XML files.
* ``.vtk`` -- legacy PolyData, big-endian binary (or ASCII), readable by almost any tool.

In ParaView: open the file (or the ``.pvd``), add a *Glyph* filter with glyph type *Sphere*,
*Scale Array* = ``radius`` and *Scale Factor* = 2 (the sphere glyph has radius 0.5).

>>> import tempfile, pathlib, numpy as np
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> p = write_vtk(d / "t.vtp", positions=np.zeros((2, 3)), radii=np.array([1e-3, 2e-3]))
>>> read_vtk(p).point_data["radius"].tolist()
[0.001, 0.002]
"""

from __future__ import annotations

import base64
import io
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from demcal.core.errors import ConfigError, bad_value
from demcal.core.io import atomic_write

__all__ = [
    "VtkPolyData",
    "VtkSeries",
    "read_npz",
    "read_vtk",
    "write_contacts_vtk",
    "write_npz",
    "write_series_pvd",
    "write_vtk",
]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
# dtype -> (XML type name, legacy type name); integers go out as Int32 because the legacy
# format's 64-bit integer name ("long" or "vtktypeint64") is not portable between VTK versions
_TYPES = {
    np.dtype(np.float64): ("Float64", "double"),
    np.dtype(np.float32): ("Float32", "float"),
    np.dtype(np.int32): ("Int32", "int"),
}
_FROM_XML = {"Float64": np.float64, "Float32": np.float32, "Int32": np.int32, "Int64": np.int64}
_FROM_LEGACY = {"double": np.float64, "float": np.float32, "int": np.int32}


# --------------------------------------------------------------------------------------------
# input validation


def _array(name: str, value: object, rows: int | None, cols: int | None) -> np.ndarray:
    """``value`` as a numeric array of shape (rows,) or (rows, cols); None means any count."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        raise bad_value(f"{name}.dtype", str(arr.dtype), "a numeric array")
    want = "(N,)" if cols is None else f"(N, {cols})"
    if rows is not None:
        want = f"({rows},)" if cols is None else f"({rows}, {cols})"
    ok = arr.ndim == (1 if cols is None else 2) and (cols is None or arr.shape[1] == cols)
    if not ok or (rows is not None and arr.shape[0] != rows):
        raise bad_value(f"{name}.shape", arr.shape, f"{want}, one row per item")
    if arr.dtype.kind == "f":
        return np.ascontiguousarray(arr, dtype=np.float64)
    info = np.iinfo(np.int32)
    if arr.size and (arr.min() < info.min or arr.max() > info.max):
        raise bad_value(f"{name}", f"values in [{arr.min()}, {arr.max()}]", "32-bit integers")
    return np.ascontiguousarray(arr, dtype=np.int32)


def _time(value: object) -> float | None:
    if value is None:
        return None
    try:
        t = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise bad_value("time", value, "a finite number of seconds or None") from None
    if not np.isfinite(t):
        raise bad_value("time", value, "a finite number of seconds or None")
    return t


def _point_arrays(n: int, named: Mapping[str, object]) -> dict[str, np.ndarray]:
    """Validate per-point arrays: (n,) scalars or (n, 3) vectors, with VTK-safe names."""
    out: dict[str, np.ndarray] = {}
    for name, value in named.items():
        if value is None:
            continue
        if not isinstance(name, str) or not _NAME.match(name):
            raise bad_value("point_data name", name, "a name of letters, digits and _")
        arr = np.asarray(value)
        cols = 3 if arr.ndim == 2 else None
        out[name] = _array(name, arr, n, cols)
    return out


def _suffix(path: Path, allowed: Sequence[str]) -> str:
    suffix = path.suffix.lower()
    if suffix not in allowed:
        raise bad_value("path suffix", path.suffix or "(none)", " or ".join(allowed))
    return suffix


# --------------------------------------------------------------------------------------------
# the data model shared by the writers and the reader


@dataclass(frozen=True)
class VtkPolyData:
    """A PolyData as read back by :func:`read_vtk`: points, vertex/line cells and arrays."""

    points: np.ndarray
    verts: np.ndarray  # (n_verts,) point index of each vertex cell
    lines: np.ndarray  # (n_lines, 2) point indices of each two-point line cell
    point_data: dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    field_data: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def time(self) -> float | None:
        t = self.field_data.get("TimeValue")
        return None if t is None else float(t.ravel()[0])


def _poly(
    points: np.ndarray,
    *,
    verts: np.ndarray | None = None,
    lines: np.ndarray | None = None,
    point_data: dict[str, np.ndarray] | None = None,
    cell_data: dict[str, np.ndarray] | None = None,
    time: float | None = None,
) -> VtkPolyData:
    field_data = {} if time is None else {"TimeValue": np.array([time], dtype=np.float64)}
    return VtkPolyData(
        points=points,
        verts=np.zeros(0, np.int64) if verts is None else verts,
        lines=np.zeros((0, 2), np.int64) if lines is None else lines,
        point_data=point_data or {},
        cell_data=cell_data or {},
        field_data=field_data,
    )


# --------------------------------------------------------------------------------------------
# public writers


def write_vtk(
    path: str | os.PathLike,
    *,
    positions: object,
    radii: object,
    velocities: object = None,
    angular_velocities: object = None,
    material_ids: object = None,
    forces: object = None,
    time: float | None = None,
    point_data: Mapping[str, object] | None = None,
    binary: bool = True,
) -> Path:
    """Write particles as a VTK point cloud (``.vtp`` XML or ``.vtk`` legacy, by suffix).

    ``positions`` (N, 3) m and ``radii`` (N,) m are required; ``velocities``,
    ``angular_velocities`` and ``forces`` are (N, 3) vectors, ``material_ids`` (N,) integers,
    ``point_data`` more (N,) or (N, 3) arrays by name (e.g. a coordination number). ``time``
    (s) goes into the ``TimeValue`` field that ParaView shows as the time of the file.

    >>> import tempfile, pathlib, numpy as np
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_vtk(d / "p.vtk", positions=np.ones((1, 3)), radii=[1e-3], time=0.5).name
    'p.vtk'
    """
    path = Path(path)
    suffix = _suffix(path, (".vtp", ".vtk"))
    pos = _array("positions", positions, None, 3)
    n = pos.shape[0]
    arrays = _point_arrays(
        n,
        {
            "radius": _array("radii", radii, n, None).astype(np.float64),
            "velocity": None if velocities is None else _array("velocities", velocities, n, 3),
            "angular_velocity": None
            if angular_velocities is None
            else _array("angular_velocities", angular_velocities, n, 3),
            "force": None if forces is None else _array("forces", forces, n, 3),
            "material_id": None
            if material_ids is None
            else _integers("material_ids", material_ids, n),
        },
    )
    extra = _point_arrays(n, dict(point_data or {}))
    clash = sorted(set(extra) & set(arrays))
    if clash:
        raise bad_value("point_data name", clash[0], f"a name other than {sorted(arrays)}")
    arrays.update(extra)
    poly = _poly(pos, verts=np.arange(n), point_data=arrays, time=_time(time))
    return _write(path, suffix, poly, binary)


def write_contacts_vtk(
    path: str | os.PathLike,
    *,
    points_i: object,
    points_j: object,
    forces: object,
    time: float | None = None,
    binary: bool = True,
) -> Path:
    """Write a contact network: one line per contact from ``points_i`` to ``points_j``.

    Each line carries the cell vector ``force`` (M, 3) and the scalar ``force_magnitude``;
    the magnitude is also given at both end points so that ParaView's *Tube* filter can vary
    the radius with it.

    >>> import tempfile, pathlib, numpy as np
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> p = write_contacts_vtk(d / "c.vtp", points_i=np.zeros((1, 3)), points_j=np.ones((1, 3)),
    ...                        forces=[[0.0, 0.0, 2.0]])
    >>> read_vtk(p).cell_data["force_magnitude"].tolist()
    [2.0]
    """
    path = Path(path)
    suffix = _suffix(path, (".vtp", ".vtk"))
    pi = _array("points_i", points_i, None, 3)
    m = pi.shape[0]
    pj = _array("points_j", points_j, m, 3)
    f = _array("forces", forces, m, 3).astype(np.float64)
    mag = np.linalg.norm(f, axis=1)
    # points 0..m-1 are the i ends, m..2m-1 the j ends
    points = np.concatenate([pi, pj]).astype(np.float64)
    lines = np.stack([np.arange(m), np.arange(m, 2 * m)], axis=1)
    poly = _poly(
        points,
        lines=lines,
        point_data={"force_magnitude": np.concatenate([mag, mag])},
        cell_data={"force": f, "force_magnitude": mag},
        time=_time(time),
    )
    return _write(path, suffix, poly, binary)


def write_npz(path: str | os.PathLike, **arrays: object) -> Path:
    """Write named arrays to a compressed ``.npz`` file atomically.

    Object arrays are refused so that :func:`read_npz` never needs pickle.

    >>> import tempfile, pathlib, numpy as np
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> read_npz(write_npz(d / "s.npz", time=0.1, radii=np.ones(3)))["time"]
    array(0.1)
    """
    if not arrays:
        raise bad_value("arrays", {}, "at least one named array")
    checked = {}
    for name, value in arrays.items():
        arr = np.asarray(value)
        if arr.dtype.hasobject:
            raise bad_value(f"{name}.dtype", "object", "a numeric, boolean or string array")
        checked[name] = arr

    def writer(tmp: Path) -> None:
        # a file object, not a name: given a name, numpy appends ".npz" to the temporary file
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **checked)

    return atomic_write(path, writer)


def read_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read every array of a ``.npz`` file into a dict (pickle disabled)."""
    with np.load(Path(path), allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def write_series_pvd(
    path: str | os.PathLike, entries: Iterable[tuple[float, str | os.PathLike]]
) -> Path:
    """Write a ParaView ``.pvd`` collection so that a series of XML snapshots opens as one.

    ``entries`` are ``(time, file)`` pairs in non-decreasing time. A relative ``file`` is
    taken relative to the ``.pvd``'s folder; an absolute one is stored relative to it when
    possible, so the folder can be moved as a whole. Only XML files (``.vtp``, ``.vtu``, ...)
    can be referenced -- ParaView's PVD reader does not read legacy ``.vtk``.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_series_pvd(d / "run.pvd", [(0.0, "p_0.vtp"), (0.01, "p_1.vtp")]).name
    'run.pvd'
    """
    path = Path(path)
    _suffix(path, (".pvd",))
    rows = []
    last = -np.inf
    for k, entry in enumerate(entries):
        try:
            t_raw, name = entry
        except (TypeError, ValueError):
            raise bad_value(f"entries[{k}]", entry, "a (time, filename) pair") from None
        t = _time(t_raw)
        if t is None:
            raise bad_value(f"entries[{k}] time", t_raw, "a finite number of seconds")
        if t < last:
            raise bad_value(f"entries[{k}] time", t, f"time >= {last!r} (times in order)")
        last = t
        file = Path(name)
        if file.suffix.lower() == ".vtk":
            raise bad_value(f"entries[{k}] file", str(name), "an XML VTK file (.vtp, .vtu)")
        if file.is_absolute():
            try:
                file = Path(os.path.relpath(file, path.parent.resolve()))
            except ValueError:  # another drive on Windows: keep it absolute
                pass
        rows.append(
            f'    <DataSet timestep="{t!r}" group="" part="0" '
            f'file="{_xml_attr(file.as_posix())}"/>\n'
        )
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
        "  <Collection>\n" + "".join(rows) + "  </Collection>\n</VTKFile>\n"
    )
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


class VtkSeries:
    """Snapshots of one run: numbered ``.vtp`` files plus a ``.pvd`` kept up to date.

    The ``.pvd`` is rewritten (atomically) after every snapshot, so a run that is killed
    still leaves a series that ParaView opens.

    >>> import tempfile, pathlib, numpy as np
    >>> s = VtkSeries(pathlib.Path(tempfile.mkdtemp()), prefix="pile")
    >>> s.write(0.0, positions=np.zeros((1, 3)), radii=[1e-3]).name
    'pile_000000.vtp'
    >>> s.pvd_path.name
    'pile.pvd'
    """

    def __init__(self, folder: str | os.PathLike, prefix: str = "particles") -> None:
        if not isinstance(prefix, str) or not _NAME.match(prefix):
            raise bad_value("prefix", prefix, "a name of letters, digits and _")
        self.folder = Path(folder)
        self.prefix = prefix
        self.entries: list[tuple[float, str]] = []

    @property
    def pvd_path(self) -> Path:
        return self.folder / f"{self.prefix}.pvd"

    def write(self, time: float, **arrays: object) -> Path:
        """Write one snapshot (the keywords of :func:`write_vtk`) at ``time`` (s)."""
        name = f"{self.prefix}_{len(self.entries):06d}.vtp"
        t = _time(time)
        if t is None:
            raise bad_value("time", time, "a finite number of seconds")
        if self.entries and t < self.entries[-1][0]:
            raise bad_value("time", t, f"time >= {self.entries[-1][0]!r} (the previous one)")
        out = write_vtk(self.folder / name, time=t, **arrays)  # type: ignore[arg-type]
        self.entries.append((t, name))
        write_series_pvd(self.pvd_path, self.entries)
        return out


def _integers(name: str, value: object, n: int) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biu":
        raise bad_value(f"{name}.dtype", str(arr.dtype), "integers")
    return _array(name, arr, n, None)


def _xml_attr(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


# --------------------------------------------------------------------------------------------
# format writers


def _write(path: Path, suffix: str, poly: VtkPolyData, binary: bool) -> Path:
    render = _render_xml if suffix == ".vtp" else _render_legacy
    data = render(poly, binary)
    return atomic_write(path, lambda p: p.write_bytes(data))


def _xml_array(arr: np.ndarray, binary: bool, name: str | None = None) -> str:
    type_name = _TYPES[arr.dtype][0] if arr.dtype in _TYPES else "Int64"
    comps = 1 if arr.ndim == 1 else arr.shape[1]
    attrs = f'type="{type_name}"'
    if name is not None:
        attrs += f' Name="{name}"'
    # NumberOfTuples is optional in a Piece but required for FieldData arrays
    attrs += f' NumberOfComponents="{comps}" NumberOfTuples="{len(arr)}"'
    if binary:
        raw = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<")).tobytes()
        # header (byte count, UInt64) and data are base64-encoded separately, as VTK's own
        # writer does and its reader expects for uncompressed inline binary
        header = np.array([len(raw)], dtype="<u8").tobytes()
        body = (base64.b64encode(header) + base64.b64encode(raw)).decode("ascii")
        return f'<DataArray {attrs} format="binary">{body}</DataArray>\n'
    return f'<DataArray {attrs} format="ascii">{_ascii(arr)}</DataArray>\n'


def _ascii(arr: np.ndarray) -> str:
    buf = io.StringIO()
    fmt = "%.17g" if arr.dtype.kind == "f" else "%d"
    np.savetxt(buf, arr.reshape(len(arr), -1), fmt=fmt)
    return buf.getvalue()


def _render_xml(poly: VtkPolyData, binary: bool) -> bytes:
    n, nv, nl = len(poly.points), len(poly.verts), len(poly.lines)
    out = [
        '<?xml version="1.0"?>\n',
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n<PolyData>\n',
    ]
    if poly.field_data:
        out.append("<FieldData>\n")
        out += [_xml_array(a, binary, k) for k, a in poly.field_data.items()]
        out.append("</FieldData>\n")
    out.append(
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="{nv}" NumberOfLines="{nl}" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
    )
    for tag, arrays in (("PointData", poly.point_data), ("CellData", poly.cell_data)):
        if arrays:
            active = _active(arrays)
            out.append(f"<{tag}{active}>\n")
            out += [_xml_array(a, binary, k) for k, a in arrays.items()]
            out.append(f"</{tag}>\n")
    out += ["<Points>\n", _xml_array(poly.points, binary), "</Points>\n"]
    for tag, conn, per in (("Verts", poly.verts, 1), ("Lines", poly.lines, 2)):
        if len(conn):
            offsets = np.arange(1, len(conn) + 1, dtype=np.int64) * per
            out.append(f"<{tag}>\n")
            out.append(_xml_array(conn.reshape(-1).astype(np.int64), binary, "connectivity"))
            out.append(_xml_array(offsets, binary, "offsets"))
            out.append(f"</{tag}>\n")
    out.append("</Piece>\n</PolyData>\n</VTKFile>\n")
    return "".join(out).encode("ascii")


def _active(arrays: Mapping[str, np.ndarray]) -> str:
    """Attributes marking the first scalar and the first vector array as the active ones."""
    scal = next((k for k, a in arrays.items() if a.ndim == 1), None)
    vec = next((k for k, a in arrays.items() if a.ndim == 2), None)
    return (f' Scalars="{scal}"' if scal else "") + (f' Vectors="{vec}"' if vec else "")


def _legacy_block(arr: np.ndarray, binary: bool) -> bytes:
    if binary:
        # the legacy binary format is big-endian by definition
        return np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder(">")).tobytes() + b"\n"
    return _ascii(arr).encode("ascii")


def _render_legacy(poly: VtkPolyData, binary: bool) -> bytes:
    n = len(poly.points)
    out = [
        b"# vtk DataFile Version 3.0\n",
        b"demcal snapshot\n",
        b"BINARY\n" if binary else b"ASCII\n",
        b"DATASET POLYDATA\n",
    ]
    if poly.field_data:
        out.append(f"FIELD FieldData {len(poly.field_data)}\n".encode())
        for k, a in poly.field_data.items():
            out.append(f"{k} 1 {a.size} double\n".encode())
            out.append(_legacy_block(a.astype(np.float64), binary))
    out += [f"POINTS {n} double\n".encode(), _legacy_block(poly.points, binary)]
    for key, conn, per in (("VERTICES", poly.verts, 1), ("LINES", poly.lines, 2)):
        if len(conn):
            m = len(conn)
            cells = np.empty((m, per + 1), dtype=np.int32)
            cells[:, 0] = per
            cells[:, 1:] = conn.reshape(m, per)
            out += [f"{key} {m} {cells.size}\n".encode(), _legacy_block(cells, binary)]
    for key, arrays, count in (
        ("POINT_DATA", poly.point_data, n),
        ("CELL_DATA", poly.cell_data, len(poly.verts) + len(poly.lines)),
    ):
        if not arrays:
            continue
        out.append(f"{key} {count}\n".encode())
        for name, a in arrays.items():
            type_name = _TYPES[a.dtype][1]
            if a.ndim == 1:
                out.append(f"SCALARS {name} {type_name} 1\nLOOKUP_TABLE default\n".encode())
            else:
                out.append(f"VECTORS {name} {type_name}\n".encode())
            out.append(_legacy_block(a, binary))
    return b"".join(out)


# --------------------------------------------------------------------------------------------
# reader (for the files written above)


def read_vtk(path: str | os.PathLike) -> VtkPolyData:
    """Read a ``.vtp`` or ``.vtk`` PolyData written by this module back into arrays.

    Meant for tests, restarts and quick analyses of demcal's own files: it understands the
    subset written here (vertex and two-point line cells, uncompressed binary or ASCII), not
    every VTK file.
    """
    path = Path(path)
    suffix = _suffix(path, (".vtp", ".vtk"))
    data = path.read_bytes()
    try:
        return _parse_xml(data) if suffix == ".vtp" else _parse_legacy(data)
    except (ValueError, KeyError, IndexError, ET.ParseError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{path}: not a VTK PolyData file demcal can read ({exc})") from exc


def _decode_xml_array(el: ET.Element) -> np.ndarray:
    dtype = np.dtype(_FROM_XML[el.get("type", "")]).newbyteorder("<")
    comps = int(el.get("NumberOfComponents", "1"))
    text = (el.text or "").strip()
    if el.get("format") == "binary":
        head = base64.b64decode(text[:12])  # 8 header bytes -> 12 base64 characters
        nbytes = int(np.frombuffer(head, dtype="<u8")[0])
        body = base64.b64decode(text[12:])
        arr = np.frombuffer(body, dtype=dtype, count=nbytes // dtype.itemsize)
    else:
        arr = np.array(text.split(), dtype=dtype)
    arr = arr.astype(dtype.newbyteorder("="))
    return arr.reshape(-1, comps) if comps > 1 else arr


def _parse_xml(data: bytes) -> VtkPolyData:
    root = ET.fromstring(data)
    if root.get("type") != "PolyData":
        raise ValueError(f"type {root.get('type')!r}, expected PolyData")
    poly = root.find("PolyData")
    piece = poly.find("Piece")

    def named(parent: ET.Element | None) -> dict[str, np.ndarray]:
        if parent is None:
            return {}
        return {el.get("Name"): _decode_xml_array(el) for el in parent.findall("DataArray")}

    def cells(tag: str, per: int) -> np.ndarray:
        el = piece.find(tag)
        if el is None:
            return np.zeros((0,) if per == 1 else (0, per), dtype=np.int64)
        conn = named(el)["connectivity"].astype(np.int64)
        return conn if per == 1 else conn.reshape(-1, per)

    points = _decode_xml_array(piece.find("Points").find("DataArray")).reshape(-1, 3)
    return VtkPolyData(
        points=points,
        verts=cells("Verts", 1),
        lines=cells("Lines", 2),
        point_data=named(piece.find("PointData")),
        cell_data=named(piece.find("CellData")),
        field_data=named(poly.find("FieldData")),
    )


class _Cursor:
    """Walks a legacy VTK file: keyword lines in ASCII, data blocks in binary or ASCII."""

    def __init__(self, data: bytes) -> None:
        self.data, self.pos, self.binary = data, 0, False

    def line(self) -> str:
        while True:
            end = self.data.find(b"\n", self.pos)
            end = len(self.data) if end < 0 else end
            text = self.data[self.pos : end].decode("ascii").strip()
            self.pos = end + 1
            if text or self.pos >= len(self.data):
                return text

    def values(self, count: int, dtype: type) -> np.ndarray:
        if self.binary:
            dt = np.dtype(dtype).newbyteorder(">")
            arr = np.frombuffer(self.data, dtype=dt, count=count, offset=self.pos)
            self.pos += count * dt.itemsize
            if self.data[self.pos : self.pos + 1] == b"\n":
                self.pos += 1
            return arr.astype(np.dtype(dtype))
        tokens: list[str] = []
        while len(tokens) < count:
            tokens += self.line().split()
        return np.array(tokens, dtype=dtype)


def _parse_legacy(data: bytes) -> VtkPolyData:
    cur = _Cursor(data)
    if not cur.line().startswith("# vtk DataFile"):
        raise ValueError("missing '# vtk DataFile' header")
    cur.line()  # title
    cur.binary = cur.line().upper() == "BINARY"
    if cur.line().split() != ["DATASET", "POLYDATA"]:
        raise ValueError("expected DATASET POLYDATA")
    points = np.zeros((0, 3))
    verts, lines = np.zeros(0, np.int64), np.zeros((0, 2), np.int64)
    field_data: dict[str, np.ndarray] = {}
    sections: dict[str, dict[str, np.ndarray]] = {"POINT_DATA": {}, "CELL_DATA": {}}
    section = "POINT_DATA"
    count = 0
    while cur.pos < len(data):
        words = cur.line().split()
        if not words:
            break
        key = words[0].upper()
        if key == "FIELD":
            for _ in range(int(words[2])):
                name, comps, tuples, typ = cur.line().split()
                field_data[name] = cur.values(int(comps) * int(tuples), _FROM_LEGACY[typ])
        elif key == "POINTS":
            n = int(words[1])
            points = cur.values(3 * n, _FROM_LEGACY[words[2]]).reshape(n, 3)
        elif key in ("VERTICES", "LINES"):
            m, size = int(words[1]), int(words[2])
            cells = cur.values(size, np.int32).reshape(m, -1).astype(np.int64)[:, 1:]
            if key == "VERTICES":
                verts = cells[:, 0]
            else:
                lines = cells
        elif key in sections:
            section, count = key, int(words[1])
        elif key == "SCALARS":
            cur.line()  # LOOKUP_TABLE default
            sections[section][words[1]] = cur.values(count, _FROM_LEGACY[words[2]])
        elif key == "VECTORS":
            arr = cur.values(3 * count, _FROM_LEGACY[words[2]])
            sections[section][words[1]] = arr.reshape(count, 3)
        else:
            raise ValueError(f"unexpected keyword {words[0]!r}")
    return VtkPolyData(
        points=points,
        verts=verts,
        lines=lines,
        point_data=sections["POINT_DATA"],
        cell_data=sections["CELL_DATA"],
        field_data=field_data,
    )
