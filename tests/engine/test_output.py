"""Snapshot writers: VTK/NPZ/PVD round trips, exact legacy layout, atomicity, input checks.

Round trips compare for exact equality: binary blocks carry the float64 bits unchanged and
the ASCII variants print 17 significant digits, which round-trips every float64.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from demcal.core.errors import ConfigError
from demcal.engine import output
from demcal.engine.output import (
    VtkSeries,
    read_npz,
    read_vtk,
    write_contacts_vtk,
    write_npz,
    write_series_pvd,
    write_vtk,
)


@pytest.fixture
def snapshot(rng):
    n = 50
    return dict(
        positions=rng.normal(size=(n, 3)) * 1e-2,
        radii=rng.uniform(0.8e-3, 1.16e-3, n),
        velocities=rng.normal(size=(n, 3)),
        angular_velocities=rng.normal(size=(n, 3)) * 100,
        material_ids=rng.integers(0, 3, n),
        forces=rng.normal(size=(n, 3)) * 1e-3,
        time=0.0123,
    )


def _no_temp_files(folder):
    return [p.name for p in folder.iterdir() if p.name.endswith(".tmp")] == []


@pytest.mark.parametrize("suffix", [".vtp", ".vtk"])
@pytest.mark.parametrize("binary", [True, False], ids=["binary", "ascii"])
def test_particles_round_trip(tmp_path, snapshot, suffix, binary):
    extra = {"coordination": np.arange(50) % 7, "stress": np.ones((50, 3))}
    path = write_vtk(tmp_path / f"p{suffix}", binary=binary, point_data=extra, **snapshot)
    back = read_vtk(path)
    np.testing.assert_array_equal(back.points, snapshot["positions"])
    np.testing.assert_array_equal(back.verts, np.arange(50))
    assert back.lines.shape == (0, 2)
    pd = back.point_data
    np.testing.assert_array_equal(pd["radius"], snapshot["radii"])
    np.testing.assert_array_equal(pd["velocity"], snapshot["velocities"])
    np.testing.assert_array_equal(pd["angular_velocity"], snapshot["angular_velocities"])
    np.testing.assert_array_equal(pd["force"], snapshot["forces"])
    np.testing.assert_array_equal(pd["material_id"], snapshot["material_ids"])
    assert pd["material_id"].dtype == np.int32
    np.testing.assert_array_equal(pd["coordination"], extra["coordination"])
    np.testing.assert_array_equal(pd["stress"], extra["stress"])
    assert back.time == snapshot["time"]
    assert _no_temp_files(tmp_path)


def test_optional_arrays_and_time_can_be_left_out(tmp_path):
    for suffix in (".vtp", ".vtk"):
        back = read_vtk(write_vtk(tmp_path / f"p{suffix}", positions=np.ones((2, 3)), radii=[1, 2]))
        assert sorted(back.point_data) == ["radius"]
        assert back.point_data["radius"].dtype == np.float64
        assert back.time is None and back.field_data == {}


def test_empty_point_cloud(tmp_path):
    for suffix in (".vtp", ".vtk"):
        back = read_vtk(write_vtk(tmp_path / f"e{suffix}", positions=np.zeros((0, 3)), radii=[]))
        assert back.points.shape == (0, 3) and back.point_data["radius"].shape == (0,)


def test_legacy_ascii_layout_is_exactly_the_vtk_format(tmp_path):
    # an independent check of the format, written out by hand from the VTK file-format guide
    path = write_vtk(
        tmp_path / "two.vtk",
        positions=[[0.0, 0.0, 0.5], [1.0, 2.0, 3.0]],
        radii=[0.25, 0.5],
        material_ids=[0, 1],
        time=2.0,
        binary=False,
    )
    assert path.read_text() == (
        "# vtk DataFile Version 3.0\n"
        "demcal snapshot\n"
        "ASCII\n"
        "DATASET POLYDATA\n"
        "FIELD FieldData 1\n"
        "TimeValue 1 1 double\n"
        "2\n"
        "POINTS 2 double\n"
        "0 0 0.5\n"
        "1 2 3\n"
        "VERTICES 2 4\n"
        "1 0\n"
        "1 1\n"
        "POINT_DATA 2\n"
        "SCALARS radius double 1\n"
        "LOOKUP_TABLE default\n"
        "0.25\n"
        "0.5\n"
        "SCALARS material_id int 1\n"
        "LOOKUP_TABLE default\n"
        "0\n"
        "1\n"
    )


def test_legacy_binary_is_big_endian(tmp_path):
    pos = np.array([[1.0, 2.0, 3.0]])
    data = write_vtk(tmp_path / "b.vtk", positions=pos, radii=[0.5]).read_bytes()
    start = data.index(b"POINTS 1 double\n") + len(b"POINTS 1 double\n")
    assert data[start : start + 24] == pos.astype(">f8").tobytes()


def test_xml_marks_radius_as_the_active_scalar(tmp_path, snapshot):
    root = ET.parse(write_vtk(tmp_path / "p.vtp", **snapshot)).getroot()
    pd = root.find("PolyData/Piece/PointData")
    assert pd.get("Scalars") == "radius" and pd.get("Vectors") == "velocity"
    assert root.get("header_type") == "UInt64" and root.get("byte_order") == "LittleEndian"


@pytest.mark.parametrize("suffix", [".vtp", ".vtk"])
def test_vtk_library_reads_the_files(tmp_path, snapshot, suffix):
    """Cross-check with VTK's own readers (what ParaView uses) where vtk is installed."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    for binary in (True, False):
        path = write_vtk(tmp_path / f"p{binary}{suffix}", binary=binary, **snapshot)
        if suffix == ".vtp":
            reader = vtk.vtkXMLPolyDataReader()
        else:
            reader = vtk.vtkPolyDataReader()
            reader.ReadAllScalarsOn()
            reader.ReadAllVectorsOn()
        reader.SetFileName(str(path))
        reader.Update()
        poly = reader.GetOutput()
        assert poly.GetNumberOfVerts() == 50
        np.testing.assert_array_equal(
            vtk_to_numpy(poly.GetPoints().GetData()), snapshot["positions"]
        )
        pd = poly.GetPointData()
        np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("radius")), snapshot["radii"])
        np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("force")), snapshot["forces"])
        t = vtk_to_numpy(poly.GetFieldData().GetArray("TimeValue"))
        assert t[0] == snapshot["time"]


@pytest.mark.parametrize("suffix", [".vtp", ".vtk"])
def test_contacts_round_trip(tmp_path, rng, suffix):
    pi, pj, f = rng.normal(size=(3, 8, 3))
    back = read_vtk(write_contacts_vtk(tmp_path / f"c{suffix}", points_i=pi, points_j=pj, forces=f))
    np.testing.assert_array_equal(back.points, np.concatenate([pi, pj]))
    np.testing.assert_array_equal(back.lines, np.stack([np.arange(8), np.arange(8, 16)], axis=1))
    np.testing.assert_array_equal(back.cell_data["force"], f)
    mag = np.linalg.norm(f, axis=1)
    np.testing.assert_array_equal(back.cell_data["force_magnitude"], mag)
    np.testing.assert_array_equal(back.point_data["force_magnitude"], np.concatenate([mag, mag]))
    assert back.verts.shape == (0,)


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(positions=np.zeros((50, 2))), r"positions.shape = \(50, 2\)"),
        (dict(positions=np.zeros(150)), r"positions.shape = \(150,\)"),
        (dict(radii=np.ones(49)), r"radii.shape = \(49,\) is not allowed: expected \(50,\)"),
        (dict(velocities=np.ones((50, 2))), r"velocities.shape .* expected \(50, 3\)"),
        (dict(angular_velocities=np.ones((3, 3))), r"angular_velocities.shape"),
        (dict(forces=np.ones((50, 3, 1))), r"forces.shape"),
        (dict(material_ids=np.ones(50) * 1.5), r"material_ids.dtype = 'float64'.*integers"),
        (dict(material_ids=np.ones(49, int)), r"material_ids.shape"),
        (dict(radii=np.array(["a"] * 50)), r"radii.dtype"),
        (dict(time=float("nan")), r"time = nan"),
        (dict(point_data={"radius": np.ones(50)}), r"point_data name = 'radius'"),
        (dict(point_data={"bad name": np.ones(50)}), r"point_data name = 'bad name'"),
        (dict(point_data={"q": np.ones((50, 4))}), r"q.shape"),
    ],
)
def test_bad_particle_input_is_named(tmp_path, snapshot, change, field):
    with pytest.raises(ConfigError, match=field):
        write_vtk(tmp_path / "p.vtp", **{**snapshot, **change})
    assert list(tmp_path.iterdir()) == []


def test_bad_suffix_and_contact_shapes(tmp_path):
    with pytest.raises(ConfigError, match=r"path suffix = '.vtu'.*\.vtp or \.vtk"):
        write_vtk(tmp_path / "p.vtu", positions=np.zeros((1, 3)), radii=[1.0])
    with pytest.raises(ConfigError, match=r"points_j.shape = \(2, 3\).*\(3, 3\)"):
        write_contacts_vtk(
            tmp_path / "c.vtp",
            points_i=np.zeros((3, 3)),
            points_j=np.zeros((2, 3)),
            forces=np.zeros((3, 3)),
        )
    with pytest.raises(ConfigError, match=r"forces.shape"):
        write_contacts_vtk(
            tmp_path / "c.vtp",
            points_i=np.zeros((3, 3)),
            points_j=np.zeros((3, 3)),
            forces=np.zeros(3),
        )


def test_read_vtk_rejects_foreign_files(tmp_path):
    (tmp_path / "x.vtk").write_text("hello\n")
    (tmp_path / "x.vtp").write_text("<VTKFile type='UnstructuredGrid'/>")
    for name in ("x.vtk", "x.vtp"):
        with pytest.raises(ConfigError, match="not a VTK PolyData file demcal can read"):
            read_vtk(tmp_path / name)


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path, snapshot, monkeypatch):
    path = write_vtk(tmp_path / "p.vtp", **snapshot)
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(output, "_render_xml", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_vtk(tmp_path / "p.vtp", **snapshot)
    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_npz(tmp_path / "s.npz", x=np.ones(3))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.vtp"]


def test_npz_round_trip_keeps_dtypes_and_path(tmp_path, snapshot):
    arrays = {k: v for k, v in snapshot.items()}
    arrays["label"] = np.array(["seed", "plate"])
    arrays["flags"] = np.array([True, False])
    # a name without .npz is kept as given (numpy would append ".npz" if handed a name)
    path = write_npz(tmp_path / "state.000001", **arrays)
    assert path.name == "state.000001" and path.exists()
    assert _no_temp_files(tmp_path) and len(list(tmp_path.iterdir())) == 1
    back = read_npz(path)
    assert sorted(back) == sorted(arrays)
    for name, value in arrays.items():
        np.testing.assert_array_equal(back[name], value)
        assert back[name].dtype == np.asarray(value).dtype
    assert back["time"].shape == ()


def test_npz_refuses_objects_and_nothing(tmp_path):
    with pytest.raises(ConfigError, match="ragged.dtype = 'object'"):
        write_npz(tmp_path / "s.npz", ragged=np.array([[1], [1, 2]], dtype=object))
    with pytest.raises(ConfigError, match="at least one named array"):
        write_npz(tmp_path / "s.npz")
    assert list(tmp_path.iterdir()) == []


def test_pvd_lists_files_relative_to_itself(tmp_path):
    sub = tmp_path / "run"
    path = write_series_pvd(
        sub / "series.pvd", [(0.0, "p_0.vtp"), (0.5, sub / "p_1.vtp"), (0.5, sub / "more/p_2.vtp")]
    )
    rows = ET.parse(path).getroot().findall("Collection/DataSet")
    assert [(r.get("timestep"), r.get("file")) for r in rows] == [
        ("0.0", "p_0.vtp"),
        ("0.5", "p_1.vtp"),
        ("0.5", "more/p_2.vtp"),
    ]
    assert ET.parse(path).getroot().get("type") == "Collection"
    assert _no_temp_files(sub)


@pytest.mark.parametrize(
    "entries, match",
    [
        ([(0.1, "a.vtp"), (0.0, "b.vtp")], r"entries\[1\] time = 0.0 .*time >= 0.1"),
        ([(0.0, "a.vtk")], r"entries\[0\] file = 'a.vtk'.*XML"),
        ([(float("inf"), "a.vtp")], r"time = inf"),
        ([("soon", "a.vtp")], r"time = 'soon'"),
        ([0.0], r"entries\[0\] = 0.0 .*\(time, filename\) pair"),
    ],
)
def test_bad_pvd_entries(tmp_path, entries, match):
    with pytest.raises(ConfigError, match=match):
        write_series_pvd(tmp_path / "s.pvd", entries)
    with pytest.raises(ConfigError, match="path suffix"):
        write_series_pvd(tmp_path / "s.xml", [])


def test_series_keeps_pvd_current(tmp_path):
    series = VtkSeries(tmp_path, prefix="pile")
    for k, t in enumerate([0.0, 0.01, 0.02]):
        series.write(t, positions=np.full((3, 3), float(k)), radii=np.ones(3))
        rows = ET.parse(series.pvd_path).getroot().findall("Collection/DataSet")
        assert len(rows) == k + 1
    assert [r.get("file") for r in rows] == [
        "pile_000000.vtp",
        "pile_000001.vtp",
        "pile_000002.vtp",
    ]
    assert read_vtk(tmp_path / "pile_000002.vtp").time == 0.02
    with pytest.raises(ConfigError, match=r"time = 0.015 .*previous"):
        series.write(0.015, positions=np.zeros((1, 3)), radii=[1.0])
    with pytest.raises(ConfigError, match="prefix"):
        VtkSeries(tmp_path, prefix="a b")
