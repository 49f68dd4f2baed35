# The Python module `testbed` (experiments/python/module.cpp) against the CLI.
# Run by ctest (tests/CMakeLists.txt): /usr/bin/python3 -m pytest with
# PYTHONPATH=BUILD/python, TESTBED_CLI=BUILD/testbed, TESTBED_SOURCE=SOURCE_DIR.
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import testbed

CLI = os.environ["TESTBED_CLI"]
SOURCE = os.environ["TESTBED_SOURCE"]
TINY = dict(width=32, height=24)


def cli(tmp_path, *args):
    out = tmp_path / "cli.exr"
    subprocess.run([CLI, "-q", "--out", str(out), *args], check=True, stdout=subprocess.DEVNULL)
    return out


def cli_error(tmp_path, *args):
    p = subprocess.run([CLI, "-q", "--out", str(tmp_path / "err.exr"), *args], capture_output=True, text=True)
    assert p.returncode != 0
    return p.stderr.splitlines()[0].removeprefix("error: ")


# -- load_scene ---------------------------------------------------------------

def test_load_scene_by_name_and_path():
    s = testbed.load_scene("scene4")
    assert s.path.endswith("scenes/scene4.geom")
    assert s.luminaires == 1 and not s.mirrors and not s.dielectrics and not s.spheres and not s.media
    assert s.counts["luminaires"] == 1 and s.counts["quads"] > 0
    lo, hi = s.bounds
    assert all(a < b for a, b in zip(lo, hi))
    p = testbed.load_scene(os.path.join(SOURCE, "scenes", "scene4.geom"))
    assert p.path == os.path.join(SOURCE, "scenes", "scene4.geom") and p.bounds == s.bounds


def test_load_scene_analysis_differs_by_scene():
    assert testbed.load_scene("scene2").mirrors
    s5 = testbed.load_scene("scene5")
    assert s5.spheres and s5.dielectrics and not s5.mirrors
    assert testbed.load_scene("scene9").luminaires == 100
    c = testbed.load_scene("cloud_small")
    assert c.media and c.counts["media"] >= 1


def test_load_scene_errors(tmp_path):
    bad = tmp_path / "bad.geom"
    bad.write_text("q 0 0 0  1 0 0  0 1 0\nnonsense line here\n")
    with pytest.raises(ValueError, match=r"bad\.geom:\d+: "):
        testbed.load_scene(bad)
    with pytest.raises(ValueError, match="no such scene file"):
        testbed.load_scene("no_such_scene_anywhere")


# -- render -------------------------------------------------------------------

def test_render_result():
    r = testbed.render("scene4", integrator="pt", spp=4, **TINY)
    assert r.image.dtype == np.float32 and r.image.shape == (24, 32)
    assert np.isfinite(r.image).all() and r.image.mean() > 0
    assert r.stats["spp"] == 4 and r.stats["integrator"] == "pt" and r.stats["width"] == 32
    assert r.stats["mean_radiance"] == pytest.approx(float(r.image.astype(np.float64).mean()), rel=1e-5)
    assert r.error is None and r.layers == {}


def test_stats_are_the_cli_sidecar(tmp_path):
    out = cli(tmp_path, "--scene", "scene4.geom", "--integrator", "bdpt", "--spp", "2", "--width", "32", "--height", "24")
    sidecar = json.loads(out.with_suffix(".json").read_text())
    r = testbed.render("scene4", spp=2, **TINY)
    assert set(r.stats) == set(sidecar) - {"files"}  # files: what --out wrote
    for k in ("spp", "seed", "sampler", "max_bounces", "params", "scene_features", "scene_counts", "mean_radiance"):
        assert r.stats[k] == sidecar[k], k


def test_extra_layers_and_reference():
    r = testbed.render("scene4", integrator="bdpt", spp=2, params={"strategies": True, "strategies_max": 3}, **TINY)
    assert r.layers and all(a.shape == (24, 32) and a.dtype == np.float32 for a in r.layers.values())
    ref = testbed.render("scene4", integrator="bdpt", spp=8, seed=99, **TINY).image
    e = testbed.render("scene4", integrator="bdpt", spp=2, reference=ref, **TINY).error
    diff = r.image.astype(np.float64) - ref
    assert e["rmse"] == pytest.approx(np.sqrt((diff ** 2).mean()), rel=1e-4)
    with pytest.raises(ValueError, match="reference"):
        testbed.render("scene4", spp=1, reference=np.zeros((3, 3), np.float32), **TINY)


@pytest.mark.parametrize("kw, cli_args", [
    (dict(width=0), ["--width", "0"]),
    (dict(height=70000), ["--height", "70000"]),
    (dict(max_bounces=65), ["--max-bounces", "65"]),
    (dict(time=-1.0), ["--time", "-1"]),
    (dict(threads=5000), ["--threads", "5000"]),
    (dict(params={"bogus": 1}), ["-p", "bogus=1"]),
    (dict(integrator="pt", params={"nee": "maybe"}), ["--integrator", "pt", "-p", "nee=maybe"]),
])
def test_parameter_errors_have_the_cli_messages(tmp_path, kw, cli_args):
    with pytest.raises(ValueError) as e:
        testbed.render("scene4", spp=1, **{**TINY, **kw})
    assert str(e.value) == cli_error(tmp_path, "--scene", "scene4.geom", "--spp", "1", "--width", "32", "--height", "24", *cli_args)


@pytest.mark.parametrize("flag, key, value, kw", [
    ("--width", "width", "0", dict(width=0)),
    ("--height", "height", "70000", dict(height=70000)),
    ("--max-bounces", "max_bounces", "65", dict(max_bounces=65)),
    ("--threads", "threads", "1025", dict(threads=1025)),
    ("--vfov", "camera.vfov", "180", dict(camera={"vfov": 180.0})),
    ("--seed", "seed", "-1", None),  # the module's seed is unsigned: Python refuses -1 itself (TypeError)
])
def test_one_table_of_limits(tmp_path, flag, key, value, kw):
    """A bad value gets the same words on the command line, from Python and in an
    experiment config: the limits are one table (experiments/limits.h)."""
    cli_msg = cli_error(tmp_path, "--scene", "scene4.geom", "--spp", "1", "--width", "32", "--height", "24", flag, value)
    assert cli_msg.startswith(flag + " must be "), cli_msg
    if kw is not None:
        with pytest.raises(ValueError) as e:
            testbed.render("scene4", spp=1, **{**TINY, **kw})
        assert str(e.value) == cli_msg
    top, table = (key, "") if "." not in key else ("", key.split(".")[1])
    cfg = tmp_path / "limits.toml"
    cfg.write_text('name = "limits"\nscenes = ["scene4.geom"]\n' + (f"{top} = {value}\n" if top else "")
                   + '[budget]\nspp = [1]\n[reference]\nintegrator = "pt"\nspp = 4\n'
                   + '[[integrators]]\nlabel = "pt"\nintegrator = "pt"\n' + (f"[camera]\n{table} = {value}\n" if table else ""))
    p = subprocess.run([CLI, "--experiment", str(cfg), "--out", str(tmp_path / "out"), "-q"], capture_output=True, text=True)
    assert p.returncode == 1
    assert p.stderr.strip().endswith(f"{key} {cli_msg.removeprefix(flag + ' ')}"), p.stderr


def test_other_bad_arguments():
    with pytest.raises(ValueError, match="unknown integrator 'foo'"):
        testbed.render("scene4", integrator="foo", **TINY)
    with pytest.raises(ValueError, match="unknown sampler"):
        testbed.render("scene4", sampler="x", **TINY)
    with pytest.raises(ValueError, match="camera: unknown key"):
        testbed.render("scene4", camera={"fov": 3}, **TINY)
    with pytest.raises(ValueError, match="--vfov"):
        testbed.render("scene4", camera={"vfov": 0}, **TINY)
    with pytest.raises(TypeError):
        testbed.render("scene4", spp="many", **TINY)


@pytest.mark.parametrize("integrator, params, extra", [
    ("bdpt", {}, ["--sampler", "sobol"]),
    ("pt", {"nee": False}, ["--sampler", "independent", "--max-bounces", "3"]),
    ("lt", {}, ["--sampler", "stratified", "--seed", "7"]),
])
def test_same_bits_as_the_cli(tmp_path, integrator, params, extra):
    args = ["--scene", "scene4.geom", "--integrator", integrator, "--spp", "3", "--width", "40", "--height", "30",
            "--lookfrom", "2", "1.5", "-2.5", "--vfov", "50", *extra]
    for k, v in params.items():
        args += ["-p", f"{k}={str(v).lower()}"]
    expected, _ = testbed.read_exr(cli(tmp_path, *args))
    kw = dict(sampler=extra[1], max_bounces=int(extra[3]) if "--max-bounces" in extra else 5,
              seed=int(extra[3]) if "--seed" in extra else 1)
    scene = testbed.load_scene("scene4")
    for threads in (1, 2, 0):
        img = testbed.render(scene, integrator=integrator, spp=3, width=40, height=30, threads=threads, params=params,
                             camera={"lookfrom": (2, 1.5, -2.5), "vfov": 50}, **kw).image
        assert np.array_equal(img, expected), f"threads={threads}"


def test_scene_object_and_name_render_alike():
    a = testbed.render(testbed.load_scene("scene4"), integrator="pt", spp=2, **TINY).image
    b = testbed.render("scene4.geom", integrator="pt", spp=2, **TINY).image
    assert np.array_equal(a, b)


# -- progress and Ctrl-C ------------------------------------------------------

def test_progress_once_per_pass():
    calls = []
    r = testbed.render("scene4", integrator="pt", spp=5, progress=lambda *a: calls.append(a), **TINY)
    assert [c[0] for c in calls] == [1, 2, 3, 4, 5]
    assert all(c[1] == 5 for c in calls)
    assert all(b[2] >= a[2] >= 0 for a, b in zip(calls, calls[1:]))
    assert r.stats["spp"] == 5


def test_progress_bar(capfd):
    testbed.render("scene4", integrator="pt", spp=3, progress=True, **TINY)
    err = capfd.readouterr().err
    assert "3 spp" in err and "[" in err


def test_progress_exception_stops_the_render():
    def boom(done, spp, elapsed):
        if done == 2:
            raise RuntimeError("stop here")
    with pytest.raises(RuntimeError, match="stop here") as e:
        testbed.render("scene4", integrator="pt", spp=1000, progress=boom, **TINY)
    assert e.value.result.stats["spp"] == 2


def test_ctrl_c_stops_at_the_end_of_the_pass():
    main = threading.get_ident()
    timer = threading.Timer(0.5, lambda: signal.pthread_kill(main, signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt) as e:
        testbed.render("scene4", integrator="bdpt", spp=1_000_000, width=64, height=48)
    took = time.monotonic() - start
    timer.join()
    assert took < 5
    r = e.value.result
    assert 0 < r.stats["spp"] < 1_000_000 and r.image.shape == (48, 64)


def test_the_gil_is_released():
    # A Python thread keeps counting while a render runs.
    count = [0]
    stop = threading.Event()
    def spin():
        while not stop.is_set():
            count[0] += 1
            time.sleep(0.001)
    t = threading.Thread(target=spin)
    t.start()
    testbed.render("scene4", integrator="bdpt", time=0.5, width=64, height=48)
    stop.set()
    t.join()
    assert count[0] > 50


# -- integrators --------------------------------------------------------------

def test_integrators_match_the_cli_list():
    listing = subprocess.run([CLI, "--list"], capture_output=True, text=True, check=True).stdout
    infos = testbed.integrators()
    assert [i["name"] for i in infos] == [l.split(":")[0].strip() for l in listing.splitlines()[1:] if l.startswith("  ") and not l.startswith("    ")]
    for i in infos:
        assert i["summary"] and isinstance(i["out_of_tree"], bool)
        for p in i["params"]:
            assert f"      {p['name']}={p['default']}  {p['help']}" in listing
    pt = next(i for i in infos if i["name"] == "pt")
    assert {"name": "nee", "default": "true"}.items() <= next(p for p in pt["params"] if p["name"] == "nee").items()
    assert pt["capabilities"]["media"]
    # The declared parts, as --list prints them: pt chooses its light by light_sampler, has no light paths.
    assert pt["parts"]["light_choice"]["switches"]["light_sampler"] == ["spatial", "tree", "power", "uniform"]
    assert not pt["parts"]["light_paths"]["applies"] and pt["parts"]["light_paths"]["note"] in listing
    assert all(set(i["parts"]) == {"light_choice", "light_paths", "sampler", "mis", "media"} for i in infos)


# -- run_experiment -----------------------------------------------------------

TINY_CONFIG = """
name = "tiny"
scenes = ["scene4.geom"]
width = 160
height = 120
max_bounces = 3
repeats = 4
seed = 1
[budget]
seconds = [1, 2]
[reference]
integrator = "bdpt"
spp = 4096
seed = 1000000
[[integrators]]
label = "pt"
integrator = "pt"
[[integrators]]
label = "bdpt"
integrator = "bdpt"
[quick]
width = 16
height = 12
repeats = 1
budget = { spp = [1, 2] }
reference_spp = 16
"""


def test_run_experiment_quick(tmp_path, monkeypatch):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_CONFIG)
    monkeypatch.chdir(tmp_path)
    runs = testbed.run_experiment(cfg, quick=True, quiet=True)
    rows = runs.to_dict("records") if hasattr(runs, "to_dict") else runs
    assert len(rows) == 2 * 2  # labels x budgets
    assert {r["label"] for r in rows} == {"pt", "bdpt"} and {r["spp"] for r in rows} == {1.0, 2.0}
    assert all(r["mse"] > 0 for r in rows)
    csv = (tmp_path / "results/tiny_quick/runs.csv").read_text().splitlines()
    assert len(csv) == 5
    with pytest.raises(ValueError, match="no such config"):
        testbed.run_experiment(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("name = 3\n")
    with pytest.raises(ValueError):
        testbed.run_experiment(tmp_path / "bad.toml", out=tmp_path / "bad")
    with pytest.raises(ValueError, match="shard"):
        testbed.run_experiment(cfg, quick=True, shard="3/2")


# -- EXR ----------------------------------------------------------------------

def test_exr_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    a = rng.random((7, 11), dtype=np.float32) * 100
    v = rng.random((7, 11), dtype=np.float32)
    path = tmp_path / "x.exr"
    testbed.write_exr(str(path), a, metadata={"note": "hello", "spp": 16}, channels={"variance.Y": v})
    b, meta = testbed.read_exr(path)
    assert sys.getrefcount(b) == 2
    assert b.dtype == np.float32 and np.array_equal(a, b)
    assert meta["note"] == "hello" and meta["spp"] == "16"
    c, _ = testbed.read_exr(str(path), "variance.Y")
    assert np.array_equal(c, v)
    # Not C-contiguous and float64: converted, same values.
    d = (a.astype(np.float64).T.copy()).T
    testbed.write_exr(str(path), d)
    assert np.array_equal(testbed.read_exr(str(path))[0], a)
    with pytest.raises(ValueError):
        testbed.write_exr(str(path), np.zeros(5, np.float32))
    with pytest.raises((ValueError, OSError)):
        testbed.read_exr(str(tmp_path / "missing.exr"))


# -- reference counting -------------------------------------------------------

def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_leak_over_1000_renders():
    scene = testbed.load_scene("scene4")
    r = testbed.render(scene, integrator="pt", spp=1, width=8, height=8)
    img = r.image
    assert sys.getrefcount(img) == 3  # the result's, img, getrefcount's argument
    del r
    assert sys.getrefcount(img) == 2 and img.sum() > 0  # the pixels outlive their result
    layer = testbed.render(scene, spp=1, width=8, height=8, params={"strategies": True, "strategies_max": 2}).layers
    one = next(iter(layer.values()))
    assert sys.getrefcount(one) == 3  # the dict's, one, the argument
    del layer
    assert sys.getrefcount(one) == 2
    for _ in range(100):  # warm-up: allocator pools, TBB arenas
        testbed.render(scene, integrator="pt", spp=1, width=8, height=8)
    before = rss_bytes()
    for _ in range(1000):
        r = testbed.render(scene, integrator="pt", spp=1, width=8, height=8)
        _ = r.image, r.stats, r.layers
    grown = rss_bytes() - before
    # A leak of one 8x8 float image (256 B) plus its sidecar dict (~3 KB) per render would add >= 3 MB.
    assert grown < 1 << 20, f"RSS grew {grown} bytes over 1000 renders"


# -- experiments/tbreport.py: the module where it replaces a subprocess -------

def test_tbreport_module_and_fallback_agree(tmp_path, monkeypatch):
    sys.path.insert(0, os.path.join(SOURCE, "experiments"))
    import tbreport
    monkeypatch.setenv("TESTBED_BUILD", os.path.dirname(CLI))
    monkeypatch.setattr(tbreport, "_module", False)
    assert tbreport.module() is testbed
    a = tbreport.render(str(tmp_path / "m.exr"), "scene4.geom", "pt", params=["nee=false"], spp=2, width=24, height=16)
    via_module = tbreport.read_exr(str(tmp_path / "m.exr"))
    monkeypatch.setenv("TESTBED_NO_MODULE", "1")
    monkeypatch.setattr(tbreport, "_module", False)
    assert tbreport.module() is None
    b = tbreport.render(str(tmp_path / "c.exr"), "scene4.geom", "pt", params=["nee=false"], spp=2, width=24, height=16)
    via_cli = tbreport.read_exr(str(tmp_path / "c.exr"))
    assert via_module == via_cli and via_module[1:] == (24, 16)
    assert tbreport.read_exr(str(tmp_path / "m.exr")) == via_module  # the pure-Python reader, same values
    assert a["mean_radiance"] == b["mean_radiance"] and a["params"] == b["params"]
    assert sorted(os.listdir(tmp_path)) == ["c.exr", "c.json", "c.png", "m.exr", "m.json", "m.png"]


def test_defaults_are_the_cli_defaults(tmp_path):
    expected, _ = testbed.read_exr(cli(tmp_path, "--scene", "scene4.geom", "--spp", "2", "--width", "32", "--height", "24"))
    r = testbed.render("scene4", spp=2, **TINY)
    assert np.array_equal(r.image, expected)
    sidecar = json.loads((tmp_path / "cli.json").read_text())
    for k in ("integrator", "sampler", "seed", "max_bounces", "camera", "params"):
        assert r.stats[k] == sidecar[k], k


def test_ctrl_c_stops_an_experiment(tmp_path, monkeypatch):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_CONFIG)
    monkeypatch.chdir(tmp_path)
    main = threading.get_ident()
    timer = threading.Timer(1.0, lambda: signal.pthread_kill(main, signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        testbed.run_experiment(cfg, quiet=True)  # the full size: minutes
    timer.join()
    assert time.monotonic() - start < 10
    assert not (tmp_path / "results/tiny/runs.csv").exists()
