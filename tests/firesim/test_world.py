from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from firesim.world import geometry
from firesim.world.files import load_world, save_world
from firesim.world.town import Building, TownLayout, generate_world, measure
from plumbing.inputs import InputError

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"


def rect_bounds(footprint):
    x0, y0, x1, y1 = footprint.bounds
    return np.array([x0, y0]), np.array([x1, y1])


@pytest.mark.parametrize("seed", range(5))
def test_generated_towns_are_blocks_of_separate_buildings(seed):
    layout = TownLayout()
    world = generate_world(18, np.random.default_rng(seed), layout)
    assert world.n_buildings == 18 and world.size == (200.0, 200.0)
    boxes = [rect_bounds(b.footprint) for b in world.buildings]
    for lo, hi in boxes:
        assert (lo >= 0).all() and (hi <= 200).all()
        assert (hi - lo >= layout.min_side - 1e-9).all() and (hi - lo <= layout.max_side + 1e-9).all()
    gaps = []
    for i, (lo_a, hi_a) in enumerate(boxes):
        nearest = np.inf
        for j, (lo_b, hi_b) in enumerate(boxes):
            if i != j:
                separation = np.maximum(np.maximum(lo_b - hi_a, lo_a - hi_b), 0.0)
                assert separation.max() >= layout.min_gap - 1e-9, "buildings overlap or touch"
                nearest = min(nearest, float(np.hypot(*separation)))
        gaps.append(nearest)
    # grouped: most buildings have a neighbour close enough for fire to jump
    assert np.mean(np.array(gaps) < 10.0) > 0.5
    assert len(world.fires) == layout.initial_fires


def test_generation_is_seeded():
    a = generate_world(18, np.random.default_rng(3))
    b = generate_world(18, np.random.default_rng(3))
    c = generate_world(18, np.random.default_rng(4))
    assert all(x.footprint.equals_exact(y.footprint, 0.0) for x, y in zip(a.buildings, b.buildings, strict=True))
    assert not all(x.footprint.equals_exact(y.footprint, 0.0) for x, y in zip(a.buildings, c.buildings, strict=True))


def test_rectangles_made_at_once_are_the_rectangles_made_one_by_one():
    """`geometry.rectangles` (all of a town's buildings in one call) gives, vertex for vertex,
    what `geometry.rectangle` gives each, on random centres and sizes of every magnitude."""
    rng = np.random.default_rng(0)
    centers = rng.uniform(-1e4, 1e4, size=(500, 2)) * 10.0 ** rng.integers(-3, 2, size=(500, 1))
    sizes = rng.uniform(0.01, 50.0, size=(500, 2))
    made = geometry.rectangles(centers, sizes)
    for shape, center, size in zip(made, centers, sizes, strict=True):
        assert shape.equals_exact(geometry.rectangle(center, size), 0.0)
        assert shapely.to_wkb(shape) == shapely.to_wkb(geometry.rectangle(center, size))


@pytest.mark.parametrize("source", ["generated", "drawn"])
def test_buildings_measured_at_once_are_measured_as_their_properties(source):
    """`town.measure` (areas, centroids and radii of many buildings in one pass) gives the
    numbers each building's own properties give, to the bit: generated towns, and drawn
    polygons of many vertices, concave ones and a multipolygon among them (left to its own)."""
    rng = np.random.default_rng(1)
    if source == "generated":
        buildings = [b for s in range(20) for b in generate_world(18, np.random.default_rng(s)).buildings]
    else:
        buildings = []
        for k in range(60):
            angles = np.sort(rng.uniform(0, 2 * np.pi, size=rng.integers(3, 40)))
            radii = rng.uniform(1.0, 30.0, size=angles.size)
            ring = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]) + rng.uniform(0, 500, size=2)
            buildings.append(Building(f"p{k}", ring))
        buildings.append(Building("m", shapely.MultiPolygon([geometry.rectangle((0, 0), (2, 2)),
                                                             geometry.rectangle((9, 9), (3, 1))])))
    fresh = [Building(b.id, b.footprint) for b in buildings]
    measure(buildings)
    for measured, own in zip(buildings, fresh, strict=True):
        assert measured.area == own.area
        assert np.array_equal(measured.centroid, own.centroid)
        assert measured.radius == own.radius


def test_convex_pieces_found_at_once_are_those_found_one_by_one():
    """`geometry.convex_pieces_of` (a world's convex footprints found in a few calls into GEOS)
    gives every footprint's `convex_pieces`, in order, vertex for vertex: generated towns,
    random star-shaped polygons (convex and not), a footprint with a hole, a multipolygon."""
    rng = np.random.default_rng(0)
    footprints = [b.footprint for s in range(20) for b in generate_world(18, np.random.default_rng(s)).buildings]
    for _ in range(60):
        angles = np.sort(rng.uniform(0, 2 * np.pi, size=rng.integers(3, 12)))
        radii = rng.uniform(1.0, 9.0, size=angles.size) if rng.random() < 0.7 else np.full(angles.size, 5.0)
        star = shapely.Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
        if star.is_valid and star.area > 1.0:
            footprints.insert(int(rng.integers(len(footprints))), star)
    footprints.append(geometry.rectangle((0, 0), (10, 10)).difference(geometry.rectangle((0, 0), (2, 2))))
    footprints.append(shapely.MultiPolygon([geometry.rectangle((0, 0), (2, 2)), geometry.rectangle((9, 9), (3, 1))]))
    one_by_one = [piece for footprint in footprints for piece in geometry.convex_pieces(footprint)]
    at_once = geometry.convex_pieces_of(footprints)
    assert len(at_once) == len(one_by_one)
    for a, b in zip(at_once, one_by_one, strict=True):
        np.testing.assert_array_equal(a, b)


def _fill_block_in_python(x0, y0, side, count, rng, layout):
    """The rejection sampler as it was written in Python, through the generator's methods."""
    placed, max_side, min_side, attempts = [], layout.max_side, layout.min_side, 0
    while len(placed) < count:
        attempts += 1
        if attempts % 200 == 0:
            max_side = max(min_side, max_side * 0.8)
        if attempts % 20_000 == 0:
            min_side = max(min_side * 0.5, 1.0)
            if min_side == 1.0 and attempts > 80_000:
                return "crowded"
        w, h = rng.uniform(min_side, max_side, size=2)
        try:
            x, y = rng.uniform(x0, x0 + side - w), rng.uniform(y0, y0 + side - h)
        except ValueError:  # numpy: "high - low < 0", a building wider than the block
            return "too small"
        rect = np.array([x, y, x + w, y + h])
        gap = layout.min_gap
        if all(rect[0] >= o[2] + gap or rect[2] <= o[0] - gap or rect[1] >= o[3] + gap or rect[3] <= o[1] - gap
               for o in placed):
            placed.append(rect)
    return np.array(placed)


@pytest.mark.parametrize("layout", [TownLayout(), TownLayout(buildings_per_block=12.0), TownLayout(max_side=30.0)])
def test_compiled_blocks_draw_as_the_generators_methods(layout):
    """The compiled block filler takes the same numbers from the town's generator as
    `Generator.uniform` and places the same buildings, crowded blocks and refusals included;
    the generator goes on alike."""
    from firesim.world.blocks import fill_block

    rng = np.random.default_rng(4)
    refused = set()
    for _ in range(40):
        side, count = float(rng.uniform(3.0, 40.0)), int(rng.integers(1, 9))
        x0, y0 = (float(v) for v in rng.uniform(0, 200, 2))
        seed = int(rng.integers(2**32))
        ours, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        want = _fill_block_in_python(x0, y0, side, count, theirs, layout)
        placed, refusal = fill_block(x0, y0, side, count, ours, layout.max_side, layout.min_side, layout.min_gap)
        if isinstance(want, str):
            assert refusal is not None and ("cannot place" if want == "crowded" else "narrower") in refusal
            refused.add(want)
            continue
        assert refusal is None
        np.testing.assert_array_equal(placed, want)
        assert ours.random() == theirs.random()
    assert refused  # some blocks too small for their buildings were met


def test_a_block_too_crowded_for_its_buildings_is_refused():
    from firesim.world.town import WorldError

    with pytest.raises(WorldError, match="cannot place 35 buildings in a block of 45 m"):
        generate_world(120, np.random.default_rng(0), TownLayout(buildings_per_block=30.0, max_side=20.0))


def test_large_towns_grow_the_world():
    world = generate_world(1000, np.random.default_rng(0))
    assert world.n_buildings == 1000 and world.size[0] > 1000


def test_world_files_round_trip(tmp_path):
    world = generate_world(18, np.random.default_rng(0))
    path = tmp_path / "town.yaml"
    save_world(world, path)
    again = load_world(path)
    assert [b.id for b in again.buildings] == [b.id for b in world.buildings]
    for a, b in zip(world.buildings, again.buildings, strict=True):
        assert a.footprint.equals_exact(b.footprint, 1e-3) or a.footprint.normalize().equals_exact(
            b.footprint.normalize(), 1e-3)
    assert again.fires == world.fires


def test_rectangles_may_be_given_by_centre_and_size(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump({"version": 1, "size": [50, 50], "agents": [[1, 1], [2, 2]], "fires": ["h"],
                                    "buildings": [{"id": "h", "center": [25, 25], "size": [10, 4]}]}))
    world = load_world(path)
    assert world.buildings[0].area == pytest.approx(40.0)
    assert world.agent_starts.shape == (2, 2) and world.fires == ("h",)


@pytest.mark.parametrize("doc, field", [
    ({"version": 1, "size": [50, 50], "buildings": [{"id": "a", "polygon": [[0, 0], [1, 1]]}]}, "polygon"),
    ({"version": 1, "size": [50, 50], "buildings": [{"id": "a", "center": [10, 10], "size": [2, 2]},
                                                     {"id": "a", "center": [30, 30], "size": [2, 2]}]}, "id"),
    ({"version": 1, "size": [50, 50], "buildings": [{"id": "a", "center": [49, 49], "size": [5, 5]}]}, "polygon"),
    ({"version": 1, "size": [50, 50], "fires": ["zz"], "buildings": [{"id": "a", "center": [9, 9], "size": [2, 2]}]},
     "fires"),
    ({"version": 2, "size": [50, 50], "buildings": []}, "version"),
    ({"version": 1, "size": [50, "wide"], "buildings": []}, "size"),
])
def test_bad_worlds_name_the_file_and_field(tmp_path, doc, field):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(InputError) as error:
        load_world(path)
    assert str(path) in str(error.value) and field in str(error.value)


@pytest.mark.parametrize("name", ["world_negative_size.yaml", "world_no_buildings.yaml", "world_not_a_mapping.yaml",
                                  "world_truncated.yaml"])
def test_shared_bad_worlds_are_refused(name):
    with pytest.raises(InputError) as error:
        load_world(BAD / name)
    assert name in str(error.value) and "\n" not in str(error.value)


def test_binary_and_missing_files_are_refused(tmp_path):
    binary = tmp_path / "w.yaml"
    binary.write_bytes(b"\x00\x01\x02")
    with pytest.raises(InputError, match="binary"):
        load_world(binary)
    with pytest.raises(InputError, match="no such file"):
        load_world(tmp_path / "nope.yaml")


def _points_around(footprints, rng, count, cell):
    """Cell centres around random footprints of a list, so that many lie exactly on, at a
    whole number of cells from, or inside a wall."""
    import shapely

    of = rng.integers(0, len(footprints), count)
    bounds = shapely.bounds(footprints)[of]
    x = (np.floor(rng.uniform(bounds[:, 0] - 6, bounds[:, 2] + 6) / cell) + 0.5) * cell
    y = (np.floor(rng.uniform(bounds[:, 1] - 6, bounds[:, 3] + 6) / cell) + 0.5) * cell
    return of, x, y


_TOWNS = Path(__file__).parents[1] / "data" / "towns"  # the hostile towns
_MAPS = Path(__file__).parents[2] / "firesim" / "data" / "maps"  # the bundled real towns
_REAL = sorted(_TOWNS.glob("*.geojson")) + sorted(_MAPS.glob("*.geojson"))


@pytest.mark.parametrize("source", ["generated", *_REAL], ids=lambda s: getattr(s, "stem", s))
def test_wall_distance_is_shapelys_to_the_bit(source):
    """The rasteriser's distances (segments measured as GEOS measures them) equal shapely's, for
    rectangles on the grid and real footprints with holes, parts and slanted walls."""
    import shapely

    from firesim.world.grid import wall_distance

    rng = np.random.default_rng(3)
    if source == "generated":
        worlds = [generate_world(n, np.random.default_rng(s)) for s in range(6) for n in (4, 18, 50)]
    else:
        worlds = [load_world(source)]
    for world in worlds:
        footprints = np.array([b.footprint for b in world.buildings], dtype=object)
        for cell in (1.0, 2.0, 2.5):
            of, x, y = _points_around(footprints, rng, 2000, cell)
            expected = shapely.distance(footprints[of], shapely.points(np.column_stack([x, y])))
            np.testing.assert_array_equal(wall_distance(footprints, of, x, y), expected)
