"""quadproj.dask.remap_maps on a LocalCluster of 2 worker processes: tiles of rows that equal the in-memory maps
bit for bit for every view type and scene (a range image from a dask array too), written to Zarr by the workers
and to the EXR map file from the client a few tiles at a time."""
import numpy as np
import pytest

from quadproj.maps import SceneRange, ScenePlane, SceneSphere, remap_maps
from quadproj.maps.exr_files import read_maps_exr, write_maps_exr
from quadproj.views import CylindricalView, EquirectangularView, PerspectiveView, StereographicView

from .test_maps import camera

da = pytest.importorskip("dask.array")
pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")
import dask  # noqa: E402

import quadproj.dask as qdask  # noqa: E402

MAP_FIELDS = ("map_x", "map_y", "valid")


@pytest.fixture(scope="module")
def client():
    with qdask.start_client(workers=2, threads_per_worker=1, memory_limit="1GiB") as client:
        yield client


def inside(view):
    """``view`` centred inside the hyperboloid's bowl region of tests/test_maps.camera()."""
    view.center = camera().to_world(np.array([[0.0, 0.0, -1.5]]))[0]
    return view


def assert_same_maps(got, want):
    for name in MAP_FIELDS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert np.array_equal(a, b, equal_nan=True), name  # bit for bit, NaN where invalid


@pytest.mark.parametrize("view", [
    EquirectangularView(80, 40), CylindricalView(80, 30), StereographicView(60, 61, f=15.0),
    PerspectiveView(48, 33, K=np.array([[20.0, 0, 23.5], [0, 20.0, 16.0], [0, 0, 1]])),
], ids=["equirectangular", "cylindrical", "stereographic", "perspective"])
def test_tiles_on_two_processes_equal_the_in_memory_maps(client, view):
    cat, view = camera(), inside(view)
    scene = SceneSphere(20.0, center=view.center)
    lazy = qdask.remap_maps(cat, view, scene, tile_rows=7)  # uneven: the last tile is shorter
    assert lazy.map_x.chunks[0][:2] == (7, 7) and lazy.map_x.chunks[1] == (view.width,)
    want = remap_maps(cat, view, scene)
    assert_same_maps(lazy.compute(), want)
    assert want.valid.sum() > 50 and (~want.valid).any() or isinstance(view, PerspectiveView)


def test_plane_and_dask_range_scenes(client):
    cat, view = camera(), inside(EquirectangularView(64, 32))
    floor = ScenePlane(point=view.center - [0, 0, 3.0], normal=(0, 0, 1))
    assert_same_maps(qdask.remap_maps(cat, view, floor, tile_rows=5).compute(), remap_maps(cat, view, floor))
    d, _ = view.directions(view.pixel_grid(np.arange(view.height)))
    ranges = floor.distance(view.center, d).reshape(view.height, view.width)
    want = remap_maps(cat, view, SceneRange(ranges))
    lazy_ranges = da.from_array(ranges, chunks=(9, 16))  # chunked unlike the tiles: rechunked to them
    assert_same_maps(qdask.remap_maps(cat, view, SceneRange(lazy_ranges), tile_rows=6).compute(), want)
    assert_same_maps(qdask.remap_maps(cat, view, SceneRange(ranges), tile_rows=6).compute(), want)


def test_bad_arguments_are_the_in_memory_errors():
    cat, view = camera(), inside(EquirectangularView(16, 8))
    for bad in (dict(scene=SceneRange(np.ones((3, 3)))), dict(scene="sky"), dict(camera="cam"),
                dict(engine="numba"), dict(device="tpu")):
        arguments = dict(camera=cat, view=view, scene=SceneSphere(5.0)) | bad
        with pytest.raises(ValueError) as in_memory:
            remap_maps(**arguments)
        with pytest.raises(ValueError) as lazily:
            qdask.remap_maps(**arguments)
        assert str(lazily.value) == str(in_memory.value)
    with pytest.raises(ValueError, match="tile_rows must be a positive integer"):
        qdask.remap_maps(cat, view, SceneSphere(5.0), tile_rows=0)


def test_zarr_written_by_the_workers_and_exr_from_the_client_in_tiles(client, tmp_path, monkeypatch):
    cat, view = camera(), inside(EquirectangularView(96, 48))
    scene = SceneSphere(20.0, center=view.center)
    want = remap_maps(cat, view, scene)
    lazy = qdask.remap_maps(cat, view, scene, tile_rows=8)
    qdask.write_zarr(lazy, tmp_path / "maps.zarr", compute=True)
    stored = zarr.open(str(tmp_path / "maps.zarr"), mode="r")
    assert stored["map_x"].chunks == (8, 96)
    for name in MAP_FIELDS:
        assert np.array_equal(stored[name][:], getattr(want, name), equal_nan=True), name

    computed_rows = []
    compute = dask.compute

    def counting_compute(*tiles, **kwargs):
        results = compute(*tiles, **kwargs)
        computed_rows.append(sum(len(tile[0]) for tile in results))
        return results

    monkeypatch.setattr(dask, "compute", counting_compute)
    description = {"view": "equirectangular"}
    qdask.write_maps_exr(tmp_path / "tiles.exr", lazy, description, source_size=(640, 480), tiles_in_flight=2)
    monkeypatch.undo()
    assert computed_rows == [16, 16, 16]  # 2 tiles of 8 rows at a time, never the whole map here
    write_maps_exr(tmp_path / "whole.exr", want, description, source_size=(640, 480))
    (tiled, tiled_description), (whole, whole_description) = (read_maps_exr(tmp_path / name)
                                                              for name in ("tiles.exr", "whole.exr"))
    assert tiled_description == whole_description == dict(description, source_size=[640, 480])
    assert_same_maps(tiled, whole)
    assert_same_maps(tiled, want)
