"""The cutflow Python module (pytest; run by CTest as `python_module`, PYTHONPATH=build/python)."""
import json
import os
import pathlib

import numpy as np
import pytest

import cutflow

SPOT = str(pathlib.Path(__file__).resolve().parents[2] / "examples" / "data" / "spot.obj")


def test_load_mesh_gives_numpy_arrays_and_the_loader_report():
    V, F, info = cutflow.load_mesh(SPOT)
    assert V.dtype == np.float64 and V.shape[1] == 3
    assert F.dtype == np.int32 and F.shape[1] == 3
    assert info["faces"] == F.shape[0] and info["vertices"] == V.shape[0]


def test_cut_on_arrays_gives_the_cut_mesh_uvs_and_report(tmp_path):
    V, F, _ = cutflow.load_mesh(SPOT)
    seen = []
    r = cutflow.cut(V, F, iters=2, length=1, progress=lambda rec: seen.append(rec["iter"]))  # one flow
    assert r.status in ("ok", "warning")
    assert seen == [0, 1, 2]
    assert r.vertices.dtype == np.float64 and r.faces.dtype == np.int32
    assert r.faces.max() < r.vertices.shape[0]
    assert r.uv.shape == (3 * r.faces.shape[0], 2)
    assert r.uv_faces.shape == r.faces.shape and r.uv_faces.max() < r.uv.shape[0]
    assert r.chart_of_face.shape == (r.faces.shape[0],) and r.chart_of_face.dtype == np.int32
    assert r.metrics["charts"] == r.chart_of_face.max() + 1
    assert all(p.shape[1] == 3 for p in r.cut_polylines) and r.cut_polylines
    assert r.report["options"]["max_iterations"] == 2
    r.write(str(tmp_path))
    assert json.loads((tmp_path / "report.json").read_text()) == r.report
    for name in ("cut.obj", "cut_mesh.obj", "fields.ply", "pattern.svg", "preview.png"):
        assert (tmp_path / name).exists(), name


def test_cut_file_takes_the_cli_names_and_a_false_progress_stops():
    r = cutflow.cut_file(SPOT, init="normals:4", energy="hencky", iters=30, no_flatten=True,
                         progress=lambda rec: rec["iter"] < 1)
    assert r.stop_reason == "interrupted" and r.status == "interrupted"
    assert len(r.report["iterations"]) == 2
    assert r.report["options"]["energy"] == "hencky"
    assert r.uv.shape == (0, 2) and (r.chart_of_face == -1).all()


def test_bad_options_raise_value_error_with_the_library_message():
    with pytest.raises(ValueError, match=r"max_iterations \(--iters\) must be >= 0"):
        cutflow.cut_file(SPOT, iters=-1)
    with pytest.raises(ValueError, match="unknown option 'iterations'"):
        cutflow.cut_file(SPOT, iterations=3)
    with pytest.raises(ValueError):
        cutflow.cut_file(SPOT, energy="elastic")


def test_bad_files_raise_with_the_loader_reason(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    with pytest.raises(cutflow.InvalidInputError, match="bad.obj"):
        cutflow.load_mesh(str(bad))
    with pytest.raises(OSError, match="missing.obj"):
        cutflow.cut_file(str(tmp_path / "missing.obj"))


def test_an_exception_in_progress_is_raised_after_the_flow():
    def boom(rec):
        raise KeyError("stop here")
    with pytest.raises(KeyError, match="stop here"):
        cutflow.cut_file(SPOT, iters=5, progress=boom)


def test_every_flow_flag_of_the_cli_is_an_option_here():
    cli = os.environ.get("CUTFLOW_CLI")
    if not cli:
        pytest.skip("CUTFLOW_CLI is not set (CTest sets it)")
    import re
    import subprocess
    help_text = subprocess.run([cli, "flow", "--help"], capture_output=True, text=True, check=True).stdout
    flags = set(re.findall(r"^\s+(--[a-z][a-z-]*)", help_text, re.M)) - {"--output", "--quiet", "--help"}
    assert len(flags) > 30
    missing = sorted(f for f in flags if f[2:].replace("-", "_") not in cutflow.option_names())
    assert not missing, f"flags without a Python option: {missing}"


def test_new_options_reach_the_library():
    r = cutflow.cut_file(SPOT, iters=1, length=1, map="isometric", uv="atlas", penalty_form="diagonal",
                         hide_from=["1,0,0"], hide_weight=2.0, padding=3, remesh="auto",
                         remesh_size=(0.01, 0.05))
    o = r.report["options"]
    assert o["map"] == "isometric" and o["penalty_form"] == "diagonal" and o["hide_weight"] == 2.0
    assert o["hide_from"] == ["1,0,0"] and o["atlas_padding"] == 3
    assert o["preprocessing"]["remesh_size"] == [0.01, 0.05]
    with pytest.raises(ValueError, match=r"map \(--map\)"):
        cutflow.cut_file(SPOT, map="conformal-ish")
    with pytest.raises(ValueError, match="max_distortion"):
        cutflow.cut_file(SPOT, max_distortion=0.1, length=1)
