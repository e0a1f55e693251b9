"""The Python package against the library and the command-line tool (`hofcr bake`).

The CLI comparisons run where the `hofcr` binary is found: `$HOFCR_BIN`, else
`../target/{debug,release}/hofcr` (`cargo test` builds the debug one, as `.ci/run` does).
"""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

import hofcr

ROOT = pathlib.Path(__file__).resolve().parents[2]


def hofcr_bin():
    env = os.environ.get("HOFCR_BIN")
    if env:
        return env
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("debug", "release"):
        exe = target / profile / "hofcr"
        if exe.is_file():
            return str(exe)
    return None


@pytest.fixture(scope="module")
def cornell():
    reports = []
    result = hofcr.bake("builtin:cornell", on_iteration=reports.append)
    return result, reports


def test_shapes_and_values(cornell):
    r, _ = cornell
    v = r.positions.shape[0]
    assert v > 0
    for a in (r.positions, r.normals, r.irradiance, r.radiosity):
        assert a.shape == (v, 3) and a.dtype == np.float64
    assert r.object_ids.shape == (v,) and r.vertex_ids.shape == (v,)
    assert r.irradiance_std_error is None
    assert np.all(np.isfinite(r.irradiance)) and np.all(r.irradiance >= 0)
    assert np.all(np.isfinite(r.radiosity)) and np.all(r.radiosity >= 0)
    assert r.irradiance.max() > 0
    used = np.linalg.norm(r.normals, axis=1) > 0
    assert np.allclose(np.linalg.norm(r.normals[used], axis=1), 1, atol=1e-5)
    assert 0 <= r.object_ids.min() and r.object_ids.max() < len(r.object_names)
    assert "BakeResult" in repr(r)


def test_stats_have_the_cli_keys(cornell):
    r, reports = cornell
    keys = (
        "triangles clusters vertices preprocess_seconds solve_seconds iterations converged "
        "residual elements leaf_elements links links_stored rays clamps model_bytes "
        "solution_bytes peak_heap_bytes solver basis link_bytes accepted_at_floor "
        "element_budget_reached formula_bytes"
    ).split()
    for k in keys:
        assert k in r.stats, k
    assert r.stats["solver"] == "shoot"
    assert r.stats["vertices"] <= r.positions.shape[0]
    assert r.stats["iterations"] == len(reports)
    assert "final_gather" not in r.stats


def test_callback_sees_every_iteration_in_order(cornell):
    _, reports = cornell
    assert [x["iteration"] for x in reports] == list(range(1, len(reports) + 1))
    assert set(reports[0]) == {
        "iteration", "unshot_power", "residual", "elements", "leaves", "links", "rays",
        "seconds",
    }
    assert reports[-1]["residual"] <= reports[0]["residual"]


def test_irradiance_at_the_vertices_matches_the_map(cornell):
    r, _ = cornell
    used = np.linalg.norm(r.normals, axis=1) > 0
    idx = np.flatnonzero(used)[::7]
    # Slightly above the surface, about the vertex normal: the map's value at the nearest
    # point, which at a vertex is one of its faces' values (the vertex value averages them).
    pts = r.positions[idx] + 1e-4 * r.normals[idx]
    e = r.irradiance_at(pts, r.normals[idx])
    assert e.shape == (len(idx), 3)
    assert np.all(np.isfinite(e)) and np.all(e >= 0)
    rel = np.abs(e - r.irradiance[idx]).sum(axis=1) / (r.irradiance[idx].sum(axis=1) + 1e-9)
    assert np.median(rel) < 0.05, np.median(rel)
    # Deterministic, and lists work as well as arrays.
    again = r.irradiance_at(pts[:3].tolist(), r.normals[idx[:3]].tolist())
    assert np.array_equal(again, e[:3])
    # Facing away from the light the surface gets less.
    down = r.irradiance_at(pts[:1], -r.normals[idx[:1]])
    assert down.sum() <= e[0].sum() + 1e-6


def test_irradiance_at_refuses_bad_shapes(cornell):
    r, _ = cornell
    with pytest.raises(ValueError, match="points must be a \\(K, 3\\) array"):
        r.irradiance_at(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="differ in length"):
        r.irradiance_at(np.zeros((2, 3)), np.ones((3, 3)))
    with pytest.raises(ValueError, match="normal non-zero"):
        r.irradiance_at(np.zeros((1, 3)), np.zeros((1, 3)))


def test_furnace_radiosity_is_two():
    r = hofcr.bake("builtin:furnace", irradiance_basis="quadratic")
    used = np.linalg.norm(r.normals, axis=1) > 0
    rad = r.radiosity[used]
    assert np.all(np.abs(rad - 2.0) < 0.05 * 2.0), (rad.min(), rad.max())
    assert r.object_names == ["box"]


def test_options_reach_the_solver():
    r = hofcr.bake(
        "builtin:furnace",
        radiosity_basis="linear",
        irradiance_basis="quadratic",
        solver="gather",
        link_error=3e-3,
        max_iterations=3,
        threads=1,
        cluster_weights=(1.0, 1.0, 1.0),
    )
    assert r.stats["solver"] == "gather"
    assert r.stats["basis"] == "linear/quadratic"
    assert r.stats["iterations"] <= 3
    # One more receiver point per axis: more rays for the same scene.
    equal = hofcr.bake("builtin:cornell", threads=1)
    receiver = hofcr.bake("builtin:cornell", link_cubature="receiver", threads=1)
    assert receiver.stats["rays"] > equal.stats["rays"]
    # Near links from planar clusters that do not fill their rectangles: refined by default.
    refined = hofcr.bake("builtin:furnace", threads=1)
    accepted = hofcr.bake("builtin:furnace", unfilled_near="accept", threads=1)
    assert refined.stats["links"] > accepted.stats["links"]
    # A concave emitter's nodes on its outline's plane or on its box's mid-rectangle (the
    # bumpy sphere's hollows).
    outline = hofcr.bake("builtin:bumpy-sphere:2000", threads=1)
    box = hofcr.bake("builtin:bumpy-sphere:2000", node_plane="box", threads=1)
    assert not np.array_equal(outline.radiosity, box.radiosity)
    # A curved parent's harmonics pushed keeping its faces' power, or by the matrix alone.
    plain = hofcr.bake("builtin:bumpy-sphere:2000", harmonic_push="basis", threads=1)
    assert not np.array_equal(outline.radiosity, plain.radiosity)
    d = hofcr.bake("builtin:plates", solver="dense", visibility="exact")
    assert d.stats["solver"] == "dense"
    assert sorted(d.object_names) == ["emitter", "receiver"]


def test_final_gather_gives_standard_errors():
    r = hofcr.bake("builtin:plates", final_gather="direct")
    assert r.irradiance_std_error is not None
    assert r.irradiance_std_error.shape == r.irradiance.shape
    assert r.stats["final_gather"]["mode"] == "direct"


def cli_error(args):
    exe = hofcr_bin()
    if exe is None:
        return None
    o = subprocess.run([exe, *args], capture_output=True, text=True)
    assert o.returncode == 1
    line = o.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


@pytest.mark.parametrize(
    "kwargs, flags, message",
    [
        ({"link_error": -1.0}, ["--link-error", "-1"], "invalid option: --link-error "),
        ({"gather_error": 0.0}, ["--gather-error", "0"], "invalid option: --gather-error "),
        ({"threads": 0}, ["--threads", "0"], "invalid option: --threads must be at least 1"),
    ],
)
def test_bad_values_raise_the_cli_message(tmp_path, kwargs, flags, message):
    with pytest.raises(hofcr.HofcrError) as e:
        hofcr.bake("builtin:furnace", **kwargs)
    text = str(e.value)
    assert text.startswith(message) and "\n" not in text
    cli = cli_error(["bake", "builtin:furnace", *flags, "--out", str(tmp_path / "x.csv")])
    if cli is not None:
        assert text == cli


def test_bad_input_raises_the_cli_message(tmp_path):
    missing = str(tmp_path / "missing.obj")
    with pytest.raises(hofcr.HofcrError) as e:
        hofcr.bake(missing)
    assert missing in str(e.value) and "\n" not in str(e.value)
    cli = cli_error(["bake", missing, "--out", str(tmp_path / "x.csv")])
    if cli is not None:
        assert str(e.value) == cli
    with pytest.raises(hofcr.HofcrError, match="builtin:nope"):
        hofcr.bake("builtin:nope")
    assert issubclass(hofcr.HofcrError, RuntimeError)


def test_bad_switches_and_keywords():
    with pytest.raises(hofcr.HofcrError, match="--solver 'fast' is not one of shoot, gather, dense"):
        hofcr.bake("builtin:furnace", solver="fast")
    with pytest.raises(hofcr.HofcrError, match="--radiosity-basis unknown basis `cubicle`"):
        hofcr.bake("builtin:furnace", radiosity_basis="cubicle")
    with pytest.raises(hofcr.HofcrError, match="invalid option"):
        hofcr.bake("builtin:furnace", radiosity_basis="cubic", irradiance_basis="constant")
    with pytest.raises(hofcr.HofcrError, match="--link-cubature 'both' is not one of equal, receiver"):
        hofcr.bake("builtin:furnace", link_cubature="both")
    with pytest.raises(TypeError, match="link_eror"):
        hofcr.bake("builtin:furnace", link_eror=1e-3)
    with pytest.raises(TypeError, match="on_iteration must be callable"):
        hofcr.bake("builtin:furnace", on_iteration=3)


def test_an_exception_in_the_callback_stops_the_solve():
    seen = []

    def stop(report):
        seen.append(report["iteration"])
        raise KeyError("enough")

    with pytest.raises(KeyError, match="enough"):
        hofcr.bake("builtin:cornell", on_iteration=stop)
    assert seen == [1]


ROOM = """\
[[object]]
name = "floor"
rectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 2 }

[[object]]
mesh = "statue.obj"

[[object]]
mesh = "statue.obj"
translate = [0.5, 0, 0]

[[light]]
name = "lamp, north"
corner = [-0.25, -0.25, 1]
edge_u = [0, 0.5, 0]
edge_v = [0.5, 0, 0]
emittance = [5, 5, 5]
"""


def test_objects_match_the_csv_object_column(tmp_path):
    (tmp_path / "statue.obj").write_text("v 0 0 0.1\nv 0.2 0 0.1\nv 0 0.2 0.1\nv 9 9 9\nf 1 2 3\n")
    scene = tmp_path / "room.toml"
    scene.write_text(ROOM)
    r = hofcr.bake(scene, solver="dense", visibility="exact")
    names = [r.object_names[i] for i in r.object_ids]
    expect = ["floor"] * 9 + ["statue#1"] * 4 + ["statue#2"] * 4 + ["lamp, north"] * 4
    assert names == expect
    assert r.vertex_ids.tolist()[9:17] == [0, 1, 2, 3] * 2
    # Vertex 3 of the statue is unused: its position, zeros elsewhere.
    assert r.positions[12].tolist() == [9.0, 9.0, 9.0]
    assert not r.irradiance[12].any() and not r.normals[12].any()
    exe = hofcr_bin()
    if exe is None:
        pytest.skip("no hofcr binary (set HOFCR_BIN) to compare the CSV with")
    out = tmp_path / "room.csv"
    o = subprocess.run(
        [exe, "bake", str(scene), "--solver", "dense", "--visibility", "exact", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert o.returncode == 0, o.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [row["object"] for row in rows] == names
    assert [int(row["vertex"]) for row in rows] == r.vertex_ids.tolist()
    cols = lambda *c: np.array([[float(row[k]) for k in c] for row in rows])
    assert np.allclose(cols("x", "y", "z"), r.positions, rtol=1e-6, atol=1e-7)
    assert np.allclose(cols("irr_r", "irr_g", "irr_b"), r.irradiance, rtol=1e-5, atol=1e-6)
    assert np.allclose(cols("rad_r", "rad_g", "rad_b"), r.radiosity, rtol=1e-5, atol=1e-6)


def test_the_gil_is_released_during_the_solve():
    import threading
    import time

    done = threading.Event()
    ticks = 0

    def solve():
        hofcr.bake("builtin:cornell", link_error=3e-4, threads=1)
        done.set()

    t = threading.Thread(target=solve)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    seconds = time.perf_counter() - start
    # With the GIL held for the whole solve this thread would wake once or twice.
    assert ticks > 0.2 * seconds / 0.001, (ticks, seconds)


def test_defaults_are_the_clis(cornell, tmp_path):
    """`bake` with no keywords solves as `hofcr bake` with no flags: the same irradiance."""
    exe = hofcr_bin()
    if exe is None:
        pytest.skip("no hofcr binary (set HOFCR_BIN) to compare the defaults with")
    r, _ = cornell
    out = tmp_path / "cornell.csv"
    o = subprocess.run([exe, "bake", "builtin:cornell", "--out", str(out)], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    irr = np.array([[float(row[k]) for k in ("irr_r", "irr_g", "irr_b")] for row in rows])
    assert np.allclose(irr, r.irradiance, rtol=1e-5, atol=1e-6)

