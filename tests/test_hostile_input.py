"""Hostile input, by class: every bad file or option gets one short error line, exit status 2,
nothing written, no traceback. Hypothesis generates members of each class."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from firesim.cli.main import main as firesim_main
from firesim.core.features import FEATURE_NAMES
from firesim.learning.demos import load_demos
from firesim.world.files import load_world
from learner.policy_file import load_policy
from plumbing.inputs import MAX_DEPTH, InputError, read_json, read_yaml
from strategy_game.cli.main import main as game_main
from strategy_game.demos import load_game_demos

ROOT = Path(__file__).resolve().parents[1]
BAD = Path(__file__).resolve().parent / "data" / "bad"
HOSTILE = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def command_for(case: Path, out: Path) -> tuple[object, list[str]]:
    kind = case.name.split("_")[0]
    return {
        "world": (firesim_main, ["run", "--world", str(case), "--ticks", "5", "--json", "--quiet"]),
        "firedemos": (firesim_main, ["train", "--demos", str(case), "--out", str(out), "--quiet"]),
        "firepolicy": (firesim_main, ["run", "--policy", str(case), "--ticks", "5", "--json", "--quiet"]),
        "gamedemos": (game_main, ["train", "--demos", str(case), "--out", str(out)]),
    }[kind]


@pytest.mark.parametrize("case", sorted(p for p in BAD.iterdir() if p.suffix in (".yaml", ".geojson")),
                         ids=lambda p: p.name)
def test_every_bad_file_is_one_line_naming_it_and_nothing_is_written(case, tmp_path, capsys):
    out = tmp_path / "out.yaml"
    main, argv = command_for(case, out)
    start = time.perf_counter()
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and case.name in lines[0] and len(lines[0]) < 500, captured.err
    assert captured.out == "" and not out.exists()
    assert time.perf_counter() - start < 5


# ------------------------------------------------------------------ generated hostile files

LOADERS = {"world": load_world, "firedemos": load_demos, "gamedemos": load_game_demos,
           "firepolicy": lambda p: load_policy(p, "firesim"),
           "boostedpolicy": lambda p: load_policy(p, "firesim", FEATURE_NAMES)}
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                    st.text(max_size=12), st.integers(10**30, 10**40))
documents = st.recursive(scalars, lambda children: st.one_of(
    st.lists(children, max_size=5), st.dictionaries(st.sampled_from(
        ["version", "size", "buildings", "domain", "examples", "features", "weights", "id", "polygon", "center",
         "scene", "world", "agents", "allocation", "advantages", "offense", "defense", "holes", "parts", "x",
         "trees", "feature", "threshold", "left", "right", "value"]),
        children, max_size=6)), max_leaves=30)


@HOSTILE
@given(kind=st.sampled_from(sorted(LOADERS)), document=documents, header=st.booleans())
def test_any_structure_in_any_file_is_accepted_or_an_input_error(tmp_path, kind, document, header):
    if header and isinstance(document, dict):
        domains = {"firedemos": "firesim", "firepolicy": "firesim", "boostedpolicy": "firesim",
                   "gamedemos": "strategy_game"}
        document = {"version": 1, "domain": domains.get(kind), **document}
        if kind == "boostedpolicy":
            document.setdefault("model", "boosted")
    path = tmp_path / f"{kind}.yaml"
    path.write_text(yaml.safe_dump(document))
    try:
        LOADERS[kind](path)
    except InputError as exc:
        assert str(path) in str(exc) and len(str(exc)) < 1000


@HOSTILE
@given(levels=st.integers(3, 12), width=st.integers(2, 9))
def test_alias_bombs_are_refused_before_they_expand(tmp_path, levels, width):
    lines = ["a0: &a0 [x, y]"] + [f"a{k}: &a{k} [{', '.join(f'*a{k - 1}' for _ in range(width))}]"
                                  for k in range(1, levels)]
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    start = time.perf_counter()
    with pytest.raises(InputError, match="aliases"):
        read_yaml(path)
    assert time.perf_counter() - start < 1.0


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 5_000, 200_000])
def test_deep_nesting_is_an_input_error_in_yaml_and_json(tmp_path, depth):
    for name, reader in (("deep.yaml", read_yaml), ("deep.json", read_json)):
        path = tmp_path / name
        path.write_text("[" * depth + "]" * depth)
        if name.endswith(".json") and depth <= MAX_DEPTH + 1:
            reader(path)  # JSON this shallow is fine; the loaders' types refuse what they do not expect
            continue
        with pytest.raises(InputError):
            reader(path)


PROJECT_FILES = {  # one of each kind of file the project reads, as (kind, domain) and its text
    ("policy file", "firesim"): (ROOT / "firesim/data/policies/iterated.yaml").read_text(),
    ("demonstrations file", "firesim"): (ROOT / "firesim/data/demos.yaml").read_text(),
    ("world file", None): "version: 1\nsize: [50, 50]\nbuildings:\n  - {id: b0, center: [20, 20], size: [8, 8]}\n",
    ("GeoJSON map", None): (ROOT / "tests/data/towns/courtyard.geojson").read_text(),
    ("policy file", "strategy_game"): "version: 1\ndomain: strategy_game\nfeatures: [advantage]\nweights: [1.0]\n",
    ("demonstrations file", "strategy_game"): (
        "version: 1\ndomain: strategy_game\nopponent: sneaky\nexamples:\n"
        "  - {advantages: [0.5, 0.5, 0.5], offense: [4, 0, 0], defense: [4, 0, 0]}\n"),
}
KIND_LOADERS = {  # what each loader expects, and the loader
    ("policy file", "firesim"): lambda path: load_policy(path, "firesim"),
    ("policy file", "strategy_game"): lambda path: load_policy(path, "strategy_game"),
    ("demonstrations file", "firesim"): load_demos,
    ("demonstrations file", "strategy_game"): load_game_demos,
    ("world file", None): load_world,
}


MISPLACED = [(given, expected) for given in sorted(PROJECT_FILES, key=str) for expected in sorted(KIND_LOADERS, key=str)
             if given != expected and not (given[0] == "GeoJSON map" and expected[0] == "world file")]  # a map: a world


@pytest.mark.parametrize("given_kind, expected_kind", MISPLACED)
def test_a_project_file_given_in_anothers_place_is_named_for_what_it_is(given_kind, expected_kind, tmp_path):
    """A policy given as demonstrations, a game's demonstrations given to the fire domain, a map
    given as a policy: the one line says what the file is, not that its first field is unknown."""
    path = tmp_path / ("f.geojson" if given_kind[0] == "GeoJSON map" else "f.yaml")
    path.write_text(PROJECT_FILES[given_kind])
    with pytest.raises(InputError) as refusal:
        KIND_LOADERS[expected_kind](path)
    kind, domain = given_kind
    line = str(refusal.value)
    if kind == expected_kind[0]:  # the same kind for another domain: the domain field says so
        assert f"domain: expected '{expected_kind[1]}', got '{domain}' (a {kind} for another domain)" in line
    else:
        assert f"is a{'n' if (domain or kind)[0] in 'aeiou' else ''} {domain + ' ' if domain else ''}{kind}, " \
               f"not a {expected_kind[0]}" in line
    assert str(path) in line and "\n" not in line


@HOSTILE
@given(mantissa=st.one_of(st.integers(-10**6, 10**6).map(str), st.decimals(-1000, 1000, places=3).map(str)),
       marker=st.sampled_from("eE"), sign=st.sampled_from(["", "-", "+"]), exponent=st.integers(0, 300))
def test_numbers_in_exponent_notation_are_numbers_as_people_write_them(tmp_path, mantissa, marker, sign, exponent):
    """`1e-3` is a number (YAML 1.2), not the text YAML 1.1 would make of it for want of a dot."""
    text = f"{mantissa}{marker}{sign}{exponent}"
    path = tmp_path / "n.yaml"
    path.write_text(f"weights: [{text}]\n")
    assert read_yaml(path) == {"weights": [float(text)]}


def test_a_policy_weight_written_as_1e_minus_3_is_read_as_a_number(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("version: 1\ndomain: firesim\nfeatures: [fire, size]\nweights: [1e-3, -2E2]\n")
    assert list(load_policy(path, "firesim").weights) == [0.001, -200.0]


@pytest.mark.parametrize("text", ["version: 1\nversion: 2\n", "size: [" + "9" * 5000 + ", 1]\n",
                                  "a: !!python/object:os.system ls\n", "{[1, 2]: 3}\n"])
def test_duplicate_keys_huge_literals_and_tags_are_input_errors(tmp_path, text):
    path = tmp_path / "f.yaml"
    path.write_text(text)
    with pytest.raises(InputError):
        read_yaml(path)


def test_devices_and_fifos_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    for path in (Path("/dev/zero"), fifo):
        with pytest.raises(InputError, match="not a regular file"):
            read_yaml(path)


coordinates = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-400, 400), st.text(max_size=3),
                        st.none(), st.lists(st.floats(-1, 1), max_size=3))
rings = st.lists(st.lists(coordinates, min_size=0, max_size=4), max_size=6)
geometries = st.one_of(
    st.fixed_dictionaries({"type": st.just("Polygon"), "coordinates": st.lists(rings, max_size=3)}),
    st.fixed_dictionaries({"type": st.just("MultiPolygon"), "coordinates": st.lists(st.lists(rings, max_size=2),
                                                                                       max_size=3)}),
    st.fixed_dictionaries({"type": st.sampled_from(["Point", "LineString", "Nonsense"]), "coordinates": rings}),
    scalars)
properties = st.one_of(st.none(), st.just({"building": "yes"}), st.lists(scalars, max_size=2), st.text(max_size=5),
                       st.dictionaries(st.sampled_from(["building", "osm_id"]), scalars, max_size=2))


@HOSTILE
@given(features=st.lists(st.fixed_dictionaries({"type": st.just("Feature"), "properties": properties,
                                                "geometry": geometries}), max_size=5))
def test_any_geojson_is_a_world_or_an_input_error(tmp_path, features):
    path = tmp_path / "town.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    try:
        world = load_world(path)
    except InputError as exc:
        assert str(path) in str(exc)
        return
    assert world.n_buildings >= 1 and all(math.isfinite(b.area) and b.area > 0 for b in world.buildings)


# ------------------------------------------------------------------ options


@pytest.mark.parametrize("argv", [
    ["run", "--buildings", "10000000"], ["run", "--agents", "1000000000"], ["run", "--ticks", "0"],
    ["run", "--ticks", "1e308"], ["run", "--seed", "-1"], ["run", "--seed", "9" * 5000],
    ["compare", "--policy", "default", "--trials", "100000000", "--out", "x"],
    ["train", "--iterations", str(10**12), "--out", "p.yaml"],
    ["train", "--regularization", "1e308", "--out", "p.yaml"],
    ["train", "--step-size", "1e308", "--out", "p.yaml"], ["train", "--step-size", "nan", "--out", "p.yaml"],
    ["train", "--out", "p.txt"], ["run", "--record", "out.png"],
])
def test_options_out_of_range_are_refused_with_what_is_allowed(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        firesim_main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and len(err) == 1 and "expected" in err[0] and len(err[0]) < 400
    assert list(tmp_path.iterdir()) == []


def test_outputs_under_a_file_or_equal_to_an_input_are_refused_and_the_input_kept(tmp_path, capsys):
    demos = tmp_path / "demos.yaml"
    assert firesim_main(["demos", "expert", "--count", "1", "--ticks", "80", "--out", str(demos), "--quiet"]) == 0
    before = demos.read_bytes()
    assert firesim_main(["train", "--demos", str(demos), "--out", str(demos), "--quiet"]) == 2
    assert demos.read_bytes() == before and "is also given as --demos" in capsys.readouterr().err
    for argv in (["run", "--record", str(demos / "x.rrd")], ["compare", "--policy", "default", "--out", str(demos)],
                 ["train", "--out", str(tmp_path / "demos.yaml" / "p.yaml")]):
        with pytest.raises(SystemExit) as stop:
            firesim_main(argv)
        assert stop.value.code == 2
    world = tmp_path / "w.yaml"
    world.write_text("version: 1\nsize: [60, 60]\nbuildings: [{id: a, center: [30, 30], size: [8, 8]}]\n")
    kept = world.read_bytes()
    assert firesim_main(["demos", "expert", "--world", str(world), "--count", "1", "--out", str(world)]) == 2
    assert world.read_bytes() == kept


def test_a_world_with_no_room_for_the_responders_is_refused(tmp_path, capsys):
    full = tmp_path / "full.yaml"
    full.write_text("version: 1\nsize: [20, 20]\nbuildings: [{id: a, center: [10, 10], size: [20, 20]}]\n")
    assert firesim_main(["run", "--world", str(full), "--ticks", "5"]) == 2
    assert "room for 0 responders" in capsys.readouterr().err


@pytest.mark.parametrize("world", [
    {"version": 1, "size": [1e6, 1e6], "buildings": [{"id": "a", "center": [10, 10], "size": [5, 5]}]},
    {"version": 1, "size": [1.0e308, 1.0e308], "buildings": [{"id": "a", "center": [1e300, 1e300], "size": [5, 5]}]},
])
def test_worlds_too_large_for_memory_are_refused_with_the_figure(tmp_path, world, capsys):
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(world))
    start = time.perf_counter()
    assert firesim_main(["run", "--world", str(path), "--ticks", "5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "GiB" in err[0] and "fits" in err[0]
    assert time.perf_counter() - start < 2


def test_a_map_of_one_fifty_kilometre_building_is_refused_before_allocating(tmp_path, capsys):
    ring = [[25.0, 60.0], [25.9, 60.0], [25.9, 60.45], [25.0, 60.45], [25.0, 60.0]]
    path = tmp_path / "huge.geojson"
    feature = {"type": "Feature", "properties": {"building": "yes"},
               "geometry": {"type": "Polygon", "coordinates": [ring]}}
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    assert firesim_main(["run", "--world", str(path), "--ticks", "5"]) == 2
    assert "GiB" in capsys.readouterr().err


def test_a_map_across_the_antimeridian_is_unwrapped(tmp_path):
    def square(lon):
        d = 0.0002
        return [[lon, 0.0], [lon + d, 0.0], [lon + d, d], [lon, d], [lon, 0.0]]
    path = tmp_path / "date_line.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"building": "yes"}, "geometry": {"type": "Polygon", "coordinates": [r]}}
        for r in (square(179.9996), square(-179.9999))]}))
    world = load_world(path)
    assert world.size[0] < 200  # two houses ~50 m apart, not 40,000 km


# ------------------------------------------------------------------ signals


def test_sigterm_during_a_recorded_run_leaves_a_recording_that_verifies(tmp_path):
    rrd = tmp_path / "run.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "firesim", "run", "--ticks", "100000", "--record", str(rrd)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    part = rrd.with_name(f".{rrd.name}.part")  # written beside, it takes the name when finished
    deadline = time.time() + 60
    while time.time() < deadline and (not part.exists() or part.stat().st_size < 50_000):
        time.sleep(0.2)
    assert not rrd.exists()  # nothing at the name until the recording is whole
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err[-2000:]
    from rerun.chunk import RrdReader

    assert sum(1 for _ in RrdReader(str(rrd)).stream()) > 0  # readable to its end


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signals_at_many_moments_of_a_recorded_run_all_end_it_cleanly(tmp_path, signum):
    """The class of the test above: a signal between any two bytecodes (inside a recorder's
    tick, inside a callback of compiled code, while the file closes) ends the run with 130, no
    traceback, and no recording or a whole one; the moments spread over a tick's parts."""
    from rerun.chunk import RrdReader

    rng = np.random.default_rng(int(signum))
    # From the first bytes (the world's static parts, compiled code still loading) to ticks
    # well under way (the tick batches are flushed every 256 ticks).
    for k, size in enumerate((1_000, 10_000, 50_000, 60_000, 80_000, 120_000)):
        rrd = tmp_path / f"run{k}.rrd"
        proc = subprocess.Popen([sys.executable, "-m", "firesim", "run", "--ticks", "100000", "--record", str(rrd)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        part = rrd.with_name(f".{rrd.name}.part")
        deadline = time.time() + 60
        while time.time() < deadline and (not part.exists() or part.stat().st_size < size):
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, 0.03))
        assert proc.poll() is None  # the run goes on for 100,000 ticks: the signal lands in it
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and "Traceback" not in err, err[-2000:]
        assert not part.exists()
        if rrd.exists():
            assert sum(1 for _ in RrdReader(str(rrd)).stream()) > 0


def children_of(pid: int) -> set[int]:
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry.name))
    return found


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads processes from /proc")
def test_no_pool_worker_outlives_a_killed_comparison(tmp_path):
    out = tmp_path / "cmp"
    proc = subprocess.Popen([sys.executable, "-m", "firesim", "compare", "--policy", "default", "--trials", "400",
                             "--workers", "2", "--out", str(out), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    rows = out / "trials.jsonl"
    while time.time() < deadline and not (rows.exists() and rows.read_text()):
        time.sleep(0.1)
    workers = children_of(proc.pid)
    assert workers
    proc.kill()
    proc.wait()
    deadline = time.time() + 20
    while time.time() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.2)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "zombie" not in Path(f"/proc/{w}/status").read_text().lower()]
    assert not alive


def loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads processes from /proc")
@pytest.mark.parametrize("delay", [0.0, 0.3, 1.5])
def test_ctrl_c_while_starting_up_is_a_clean_exit(delay):
    # A run far longer than the presses below (100,000 ticks took under 3 s; in CI once a first
    # press a library swallowed let it finish, exit 0: now `interrupts.check` raises it again).
    proc = subprocess.Popen([sys.executable, "-m", "firesim", "run", "--ticks", "1000000"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    # Past Python's own start-up (which no program can guard) once the command line's first
    # library is loaded; then importing the rest, parsing, building the world, or running.
    deadline = time.time() + 60
    while time.time() < deadline and not loaded(proc.pid, "_yaml") and not loaded(proc.pid, "yaml"):
        time.sleep(0.005)
    time.sleep(delay)
    for _ in range(5):  # a C extension being loaded at that instant can lose the signal: press again
        proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=3)
            break
        except subprocess.TimeoutExpired:
            continue
    else:
        proc.kill()
        _, err = proc.communicate()
    # 130, or killed by a repeated Ctrl-C while already exiting (after saying "interrupted")
    assert "Traceback" not in err and (proc.returncode == 130 or (proc.returncode == -signal.SIGINT
                                                                  and "interrupted" in err)), err[-300:]


# ------------------------------------------------------------------ paths the system refuses


@pytest.mark.parametrize("argv", [
    ["train", "--demos", "{loop}", "--out", "x.yaml"], ["run", "--world", "{loop}"], ["train", "--out", "{loop}"],
    ["run", "--ticks", "5", "--record", "{long}.rrd"],
    ["compare", "--trials", "2", "--policy", "default", "--out", "{long}"],
    ["run", "--ticks", "5", "--world", "{world}", "--record", "{world}"],
    ["run", "--ticks", "5", "--world", "{world}", "--record", "{link}"],
])
def test_a_path_the_system_refuses_or_an_output_that_is_an_input_is_one_line(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    loop = tmp_path / "loop.yaml"
    loop.symlink_to(loop)
    world = tmp_path / "w.rrd"
    world.write_text("version: 1\nsize: [200, 200]\nbuildings:\n  - {id: b0, center: [60, 40], size: [12, 8]}\n")
    (tmp_path / "link.rrd").symlink_to(world)
    before = world.read_bytes()
    names = {"loop": str(loop), "long": "n" * 300, "world": str(world), "link": str(tmp_path / "link.rrd")}
    code = None
    try:
        code = firesim_main([a.format(**names) for a in argv])
    except SystemExit as stop:
        code = stop.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "Traceback" not in err[0], err
    assert world.read_bytes() == before


# ------------------------------------------------------------------ user strings, budgets, resumes, user code


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(head=st.text(max_size=10), control=st.sampled_from(["\n", "\r", "\x1b[31m", "\x00", "\t", "\x7f"]),
       tail=st.text(max_size=30))
def test_a_user_string_with_control_characters_is_never_echoed_raw(tmp_path, head, control, tail):
    from plumbing.inputs import one_line, short_repr

    value = head + control + tail
    shown = short_repr(value)
    assert not any(ord(c) < 32 or ord(c) == 127 for c in shown)
    assert "\n" not in one_line(f"error: {value}") and "\x1b" not in one_line(value)
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({"version": 1, "domain": value, "features": ["fire"], "weights": [1.0]}))
    with pytest.raises(InputError) as error:
        load_policy(path, "firesim")
    assert tail not in str(error.value) or not tail.strip() or tail in head


@pytest.mark.parametrize("trees, message", [(60, "at most 50 trees"), (5, "add up to")])
def test_policy_budgets_are_refused_by_field_before_any_work(tmp_path, monkeypatch, trees, message):
    import learner.policy_file as policy_file

    monkeypatch.setattr(policy_file, "MAX_TREES", 50)
    leaf = {"feature": [-1], "threshold": [0.0], "left": [-1], "right": [-1], "value": [5e8 if trees == 5 else 1.0]}
    path = tmp_path / "boosted.yaml"
    path.write_text(json.dumps({"version": 1, "domain": "firesim", "model": "boosted", "features": ["fire"],
                                "trees": [leaf] * trees}))  # JSON is YAML, without aliases
    with pytest.raises(InputError, match=f"trees: .*{message}"):
        load_policy(path, "firesim", FEATURE_NAMES)


@pytest.mark.parametrize("edit", [{"policy": 1.5}, {"baseline": -0.5}, {"policy": 7.0}, {"baseline": "abc"}])
def test_resumed_rows_outside_their_ranges_are_refused_by_line(tmp_path, capsys, edit):
    out = tmp_path / "cmp"
    argv = ["compare", "--policy", "default", "--trials", "3", "--ticks", "20", "--seed", "1", "--out", str(out),
            "--quiet"]
    assert firesim_main(argv) == 0
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    rows[1].update(edit)
    (out / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    capsys.readouterr()
    assert firesim_main([*argv, "--resume"]) == 2
    assert "line 2" in capsys.readouterr().err
    (out / "settings.json").unlink()
    rows[1] = json.loads((out / "trials.jsonl").read_text().splitlines()[0])  # sound rows, but no settings
    assert firesim_main([*argv, "--resume"]) == 2
    assert "settings.json" in capsys.readouterr().err


@pytest.mark.parametrize("body, said", [("time.sleep(3600)", "did not answer within"), ("sys.exit(0)", "sys.exit(0)"),
                                        ("while True: pass", "did not answer within")])
def test_user_opponents_run_under_a_time_budget_and_their_exits_are_theirs(tmp_path, monkeypatch, capsys, body, said):
    module = f"bad_opponent_{abs(hash(body)) % 10**8}"  # one module per case: an import is cached
    (tmp_path / f"{module}.py").write_text(
        "import sys, time\nclass Bad:\n    name = 'bad'\n    def allocate(self, advantages, n_agents, rng):\n"
        f"        {body}\ndef make(): return Bad()\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    start = time.perf_counter()
    assert game_main(["run", "--opponent", f"{module}:make", "--opponent-timeout", "0.5", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0] and "bad" in err[0] and time.perf_counter() - start < 10


def test_responders_times_buildings_is_budgeted_with_an_estimate(capsys):
    start = time.perf_counter()
    assert firesim_main(["run", "--agents", "10000", "--buildings", "5000", "--ticks", "10"]) == 2
    err = capsys.readouterr().err
    assert "s a tick" in err and "50,000,000 pairs" in err and time.perf_counter() - start < 5
    from firesim.env import parallel_env

    with pytest.raises(ValueError, match="pairs"):
        parallel_env(agents=10_000, buildings=5_000)


def test_an_interrupt_lost_inside_compiled_code_arrives_again_and_other_errors_are_printed(monkeypatch):
    from plumbing import interrupts
    from plumbing.launch import _redeliver_interrupts

    reported = []
    monkeypatch.setattr(sys, "__unraisablehook__", reported.append)
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    interrupts.install()
    try:
        with pytest.raises(KeyboardInterrupt):
            _redeliver_interrupts(type("Unraisable", (), {"exc_type": KeyboardInterrupt})())  # returns at once
            deadline = time.time() + 10
            while time.time() < deadline:  # the interrupt arrives a moment later, on the main thread
                pass
    finally:
        signal.signal(signal.SIGINT, before[0])
        signal.signal(signal.SIGTERM, before[1])
    _redeliver_interrupts(type("Unraisable", (), {"exc_type": ValueError})())
    assert [u.exc_type for u in reported] == [ValueError]


# ------------------------------------------------------------------ disks, footprints and folders (round three)


def _one_line_refusal(code, capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def _run(main, argv) -> int:
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


@pytest.mark.parametrize("argv", [
    ["train", "--out", "{out}/p.yaml"], ["demos", "expert", "--count", "1", "--out", "{out}/d.yaml"],
    ["run", "--ticks", "5", "--record", "{out}/r.rrd"], ["compare", "--policy", "default", "--out", "{out}/c"],
    ["iterate", "--rounds", "1", "--out", "{out}/it"], ["learning-curve", "--out", "{out}/lc"],
    ["policy", "{policy}", "--png", "{out}/card.png"],
])
@pytest.mark.parametrize("why", ["read-only", "no permission", "no new files"])
def test_an_output_on_a_read_only_disk_is_refused_before_any_work(argv, why, tmp_path, capsys, monkeypatch):
    # As root the folder's mode would not stop a write, so the system's answers are what is simulated.
    import plumbing.commands as commands

    monkeypatch.chdir(tmp_path)  # short names, so that the refusal shows them whole
    out = tmp_path / "locked"
    out.mkdir()
    real_access, real_statvfs, real_mkstemp = os.access, os.statvfs, commands.tempfile.mkstemp
    refused = why == "no new files"  # access() allows it, the folder still refuses a file (as /proc does)
    monkeypatch.setattr(commands.os, "access",
                        lambda p, mode: refused if Path(p) == out else real_access(p, mode))

    def mkstemp(dir=None, **kwargs):
        if Path(dir) == out:
            raise FileNotFoundError(2, "No such file or directory")
        return real_mkstemp(dir=dir, **kwargs)

    monkeypatch.setattr(commands.tempfile, "mkstemp", mkstemp)

    class Flags:
        def __init__(self, path):
            self.f_flag = (os.ST_RDONLY if why == "read-only" else 0) if Path(path) == out else \
                real_statvfs(path).f_flag

    monkeypatch.setattr(commands.os, "statvfs", Flags)
    monkeypatch.setattr("firesim.learning.training.train_policy", lambda *a, **k: pytest.fail("trained first"))
    line = _one_line_refusal(_run(firesim_main, [a.format(out="locked", policy="iterated") for a in argv]), capsys)
    expected = {"read-only": "read-only", "no permission": "not writable", "no new files": "takes no new files"}[why]
    assert "'locked" in line and expected in line
    assert list(out.iterdir()) == []


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="a /proc file system (Linux)")
@pytest.mark.parametrize("argv", [["train", "--out", "/proc/p.yaml"], ["iterate", "--rounds", "1", "--out", "/proc/it"],
                                  ["demos", "author", "--web", "--out", "/proc/d.yaml"]])
def test_an_output_in_a_folder_that_takes_no_files_is_refused_whatever_its_mode(argv, capsys):
    """/proc's mode lets root write, but it takes no new file: the refusal comes before any work."""
    line = _one_line_refusal(_run(firesim_main, argv), capsys)
    assert "'/proc' takes no new files" in line or "'/proc' is not writable" in line


def test_a_writable_folders_probe_leaves_nothing_behind(tmp_path):
    from plumbing.commands import output_file, output_folder

    assert output_file((".yaml",))(str(tmp_path / "p.yaml")) == tmp_path / "p.yaml"
    assert output_folder(str(tmp_path / "new" / "deeper")) == tmp_path / "new" / "deeper"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("free_mib, when", [(0.5, "at the start"), (7.9, "at the start"), (64, "as it grows")])
def test_a_recording_on_a_full_disk_is_one_line_and_keeps_the_old_file(free_mib, when, tmp_path, capsys,
                                                                      monkeypatch):
    import shutil

    from plumbing import recording_file

    old = tmp_path / "r.rrd"
    old.write_bytes(b"an older recording")
    calls = []

    def usage(path):
        calls.append(path)
        free = free_mib if when == "at the start" or len(calls) > 1 else 16 * 1024
        return shutil._ntuple_diskusage(32 * 2**30, 0, int(free * 2**20))

    monkeypatch.setattr(recording_file.shutil, "disk_usage", usage)
    if when == "as it grows":
        monkeypatch.setattr(recording_file, "MIN_FREE", 128 * 2**20)
    line = _one_line_refusal(_run(firesim_main, ["run", "--ticks", "600", "--record", str(old)]), capsys)
    assert str(old) in line and "MiB" in line
    assert old.read_bytes() == b"an older recording"
    assert [p.name for p in tmp_path.iterdir()] == ["r.rrd"]  # no part file left beside it


def _scribble(n: int, seed: int) -> list:
    """A ring of `n` random points in a 100 m square: edges that cross each other ~n²/10 times."""
    rng = np.random.default_rng(seed)
    return (rng.random((n, 2)) * 100 + 50).round(3).tolist()


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(n=st.integers(60, 3000), seed=st.integers(0, 2**16))
def test_a_footprint_too_tangled_to_repair_is_refused_before_the_repair(tmp_path, n, seed):
    # GEOS's repair is what takes minutes (and no signal reaches it): it must never start.
    import shapely

    from firesim.world import geometry

    ring = _scribble(n, seed)
    path = tmp_path / "tangle.yaml"
    path.write_text(yaml.safe_dump({"version": 1, "size": [300, 300],
                                    "buildings": [{"id": "knot", "polygon": ring}]}))
    real = shapely.make_valid
    shapely.make_valid = lambda *a, **k: pytest.fail("repaired first")
    try:
        with pytest.raises(InputError, match="cross each other more than") as error:
            load_world(path)
    finally:
        shapely.make_valid = real
    assert "buildings[0]" in str(error.value)
    assert geometry.self_crossings(geometry.polygon(ring), geometry.MAX_CROSSINGS) > geometry.MAX_CROSSINGS


@pytest.mark.parametrize("vertices, where", [(5_001, "one footprint"), (100_000, "one footprint"),
                                             (2_600, "the world")])
def test_footprints_over_their_vertex_budget_are_refused_before_geometry(tmp_path, vertices, where, monkeypatch):
    import shapely

    from firesim.world import geometry

    monkeypatch.setattr(shapely, "make_valid", lambda *a, **k: pytest.fail("repaired first"))
    monkeypatch.setattr(geometry, "convex_pieces", lambda *a, **k: pytest.fail("triangulated first"))

    angles = np.linspace(0, 2 * np.pi, vertices, endpoint=False)
    ring = np.c_[8.5 + 0.0004 * np.cos(angles), 47.3 + 0.0004 * np.sin(angles)].tolist()
    copies = 1 if where == "one footprint" else geometry.MAX_WORLD_VERTICES // vertices + 1
    features = [{"type": "Feature", "properties": {"building": "yes"},
                 "geometry": {"type": "Polygon", "coordinates": [[[x + 0.001 * i, y] for x, y in ring]]}}
                for i in range(copies)]
    path = tmp_path / "town.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    with pytest.raises(InputError, match="vertices") as error:
        load_world(path)
    assert str(path) in str(error.value)
    assert vertices > geometry.MAX_VERTICES or copies * vertices > geometry.MAX_WORLD_VERTICES


def test_a_random_town_too_large_is_refused_before_it_is_generated(capsys, monkeypatch):
    monkeypatch.setattr("firesim.world.town.generate_world", lambda *a, **k: pytest.fail("generated first"))
    line = _one_line_refusal(firesim_main(["run", "--buildings", "100000", "--ticks", "1"]), capsys)
    assert "--buildings" in line and "GiB" in line


def test_a_learning_curve_verifies_its_points_and_is_held_while_it_runs(tmp_path, capsys, monkeypatch):
    from firesim.learning import curve
    from plumbing.inputs import locked_folder

    monkeypatch.setattr(curve, "POINTS", ((1, "scenes"), (2, "scenes")))
    argv = ["learning-curve", "--out", str(tmp_path / "lc"), "--trials", "2", "--workers", "1", "--quiet"]
    assert firesim_main(argv) == 0
    capsys.readouterr()
    policy = tmp_path / "lc" / "scenes_2" / "policy.yaml"
    kept = policy.read_bytes()
    for damage in (kept[: len(kept) // 2], kept.replace(b"fire", b"size", 1), b""):
        policy.write_bytes(damage)
        line = _one_line_refusal(firesim_main(argv + ["--resume"]), capsys)
        assert str(policy) in line and "changed" in line
    policy.write_bytes(kept)
    assert firesim_main(argv + ["--resume"]) == 0
    assert "other settings" in _one_line_refusal(firesim_main(argv[:4] + ["3", "--resume", "--quiet"]), capsys)
    with locked_folder(tmp_path / "lc", "test"):
        assert "in use" in _one_line_refusal(firesim_main(argv + ["--resume"]), capsys)
