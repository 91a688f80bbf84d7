"""score() and Evaluator against the main job's outputs on the same frames and predictions
(synthetic sets of both layouts, the real ClearGrasp sample): per_frame.csv values, summary.json,
the other OUTDIR files byte for byte; `hdc-eval report --from` and `merge` on the Evaluator's
OUTDIR."""
import csv
import json
import os

import numpy as np
import pytest

import hdc_eval
from conftest import run_cli

METRICS = ("rmse", "rel", "mae", "d105", "d110", "d125")


def biased_prediction(frame, seed):
    """A prediction with a bias, noise, holes and a few invalid values, at a size other than the
    scoring size (the protocol resizes it)."""
    rng = np.random.default_rng(seed)
    gt = frame.gt.astype(np.float64)
    base = np.where(gt > 0, gt, frame.depth)
    pred = base * 1.013 + rng.normal(0.0, 0.01, base.shape)
    pred[rng.random(base.shape) < 0.02] = 0.0
    pred[rng.random(base.shape) < 0.001] = np.nan
    return pred.astype(np.float32)


def write_predictions(ds, folder, seed):
    preds = {}
    for i, frame in enumerate(ds):
        p = biased_prediction(frame, seed + i)
        path = os.path.join(folder, frame.id + ".npy")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.save(path, p)
        preds[frame.id] = p
    return preds


def read_per_frame(path):
    with open(path, newline="") as f:
        return {(r["method"], r["frame_id"]): r for r in csv.DictReader(f)}


def as_values(row):
    return {"pixels": int(row["pixels"]), **{k: (float(row[k]) if row[k] else None) for k in METRICS}}


def cli_run(dataset_args, preds_dir, out, protocol=None):
    args = ["--pred", f"mine={preds_dir}", "--out", out, "--no-report", "--threads", "2"]
    if protocol:
        args += ["--protocol", protocol]
    run_cli(*dataset_args, *args)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def same_method_summary(ours, cli):
    strip = {"kind", "source"}
    return {k: v for k, v in ours.items() if k not in strip} == {k: v for k, v in cli.items() if k not in strip}


def evaluate_and_compare(ds, dataset_args, tmp_path, protocol_name, seed):
    preds_dir = str(tmp_path / "preds")
    preds = write_predictions(ds, preds_dir, seed)
    cli_out = str(tmp_path / "cli")
    cli = cli_run(dataset_args, preds_dir, cli_out, protocol_name)
    rows = read_per_frame(os.path.join(cli_out, "per_frame.csv"))

    protocol = hdc_eval.protocol(protocol_name) if protocol_name else None
    ev = hdc_eval.Evaluator(protocol or cli["protocol"]["name"], ["mine"])
    for frame in ds:
        alone = hdc_eval.score(preds[frame.id], frame, protocol)
        added = ev.add("mine", frame, preds[frame.id])
        expected = as_values(rows[("mine", frame.id)])
        assert {k: alone[k] for k in expected} == expected, frame.id
        assert added == alone
        # float64 predictions are accepted (and converted as the CLI converts .npy float64).
        assert hdc_eval.score(preds[frame.id].astype(np.float64), frame, protocol) == alone
    summary = ev.summary()
    assert summary["protocol"] == cli["protocol"]
    assert same_method_summary(summary["methods"]["mine"], cli["methods"]["mine"])
    assert summary["methods"]["mine"]["kind"] == "python"

    out = str(tmp_path / "py")
    ev.write(out)
    for name in ("per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl"):
        with open(os.path.join(out, name), "rb") as a, open(os.path.join(cli_out, name), "rb") as b:
            assert a.read() == b.read(), name
    with open(os.path.join(out, "summary.json")) as f:
        written = json.load(f)
    assert same_method_summary(written["methods"]["mine"], cli["methods"]["mine"])
    for key in ("dataset", "protocol", "frames_total", "frames_selected", "shard", "excluded"):
        assert written[key] == cli[key], key
    with open(os.path.join(out, "run.json")) as f, open(os.path.join(cli_out, "run.json")) as g:
        ours, theirs = json.load(f), json.load(g)
    for key in ("dataset", "protocol", "kept_predictions", "shard", "exclude", "on_error"):
        assert ours["fingerprint"][key] == theirs["fingerprint"][key], key
    assert ours["selection"] == theirs["selection"]
    return ev, out, cli


def test_transcg_matches_cli(transcg_root, tmp_path):
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    ev, out, cli = evaluate_and_compare(ds, ["--dataset", "transcg", "--root", transcg_root, "--split", "all"],
                                        tmp_path, None, 10)
    # The main job's readers of an OUTDIR accept the Evaluator's.
    run_cli("report", "--from", out, "--out", tmp_path / "report")
    assert os.path.exists(tmp_path / "report" / "report.html")
    run_cli("merge", out, "--out", tmp_path / "merged", "--no-report")
    with open(tmp_path / "merged" / "summary.json") as f:
        merged = json.load(f)
    assert same_method_summary(merged["methods"]["mine"], cli["methods"]["mine"])


def test_transcg_range_and_compat_options(transcg_root, tmp_path):
    ds = hdc_eval.TransCG(transcg_root, split="test", camera="l515", parts=("depth", "gt", "mask"))
    preds_dir = str(tmp_path / "preds")
    preds = write_predictions(ds, preds_dir, 50)
    cli = cli_run(["--dataset", "transcg", "--root", transcg_root, "--split", "test", "--camera", "l515",
                   "--max-depth", "1.0", "--compat"], preds_dir, str(tmp_path / "cli"))
    p = hdc_eval.protocol("transcg", max_depth=1.0, compat=True)
    assert p.gt_max_depth == 1.0 and p.empty_mask_rule == "zero-error-full-delta"
    ev = hdc_eval.Evaluator(p, ["mine"])
    for frame in ds:
        ev.add("mine", frame, preds[frame.id])
    assert ev.summary()["protocol"] == cli["protocol"]
    assert same_method_summary(ev.summary()["methods"]["mine"], cli["methods"]["mine"])


def test_cleargrasp_matches_cli(cleargrasp_root, tmp_path):
    ds = hdc_eval.ClearGrasp(cleargrasp_root, parts=("depth", "gt", "mask"))
    evaluate_and_compare(ds, ["--dataset", "cleargrasp", "--root", cleargrasp_root], tmp_path, None, 20)


def test_cleargrasp_real_protocol_matches_cli(cleargrasp_root, tmp_path):
    names = hdc_eval.protocol("cleargrasp-real-val").frame_set
    ds = hdc_eval.ClearGrasp(cleargrasp_root, subset=names, parts=("depth", "gt", "mask"))
    evaluate_and_compare(ds, ["--dataset", "cleargrasp", "--root", cleargrasp_root], tmp_path,
                         "cleargrasp-real-val", 30)
    whole = hdc_eval.ClearGrasp(cleargrasp_root, parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("cleargrasp-real-val", ["mine"])
    with pytest.raises(hdc_eval.MetricsError, match="subsets"):
        ev.add("mine", whole[0], whole[0].gt)


def test_cleargrasp_sample_matches_cli(cleargrasp_sample, tmp_path):
    ds = hdc_eval.ClearGrasp(cleargrasp_sample, parts=("depth", "gt", "mask"))
    evaluate_and_compare(ds, ["--dataset", "cleargrasp", "--root", cleargrasp_sample], tmp_path, None, 40)


def test_kept_predictions_let_merge_draw_its_report(transcg_root, tmp_path):
    ds = hdc_eval.TransCG(transcg_root, split="test", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["mine"], keep_predictions=True)
    for i, frame in enumerate(ds):
        ev.add("mine", frame, biased_prediction(frame, i))
    out = str(tmp_path / "py")
    ev.write(out)
    run_cli("merge", out, "--out", tmp_path / "merged")
    assert os.path.exists(tmp_path / "merged" / "report.html")
    # The stored predictions rescore to the same numbers through the main job.
    cli = cli_run(["--dataset", "transcg", "--root", transcg_root, "--split", "test"],
                  os.path.join(out, "predictions.h5"), str(tmp_path / "cli"))
    assert same_method_summary(ev.summary()["methods"]["mine"], cli["methods"]["mine"])


def test_inputs_through_buffer_protocol_and_array_interface(transcg_root):
    torch = pytest.importorskip("torch")
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    frame = ds[0]
    pred = biased_prediction(frame, 1)
    expected = hdc_eval.score(pred, frame, "transcg")
    assert hdc_eval.score(torch.from_numpy(pred), frame, "transcg") == expected  # __array__
    assert hdc_eval.score(memoryview(pred), frame, "transcg") == expected  # buffer protocol
    assert hdc_eval.score(pred[None, None], frame, "transcg") == expected  # (1, 1, H, W)
    assert hdc_eval.score(pred.astype(np.float16), frame, "transcg")["pixels"] == expected["pixels"]
    assert hdc_eval.score(np.asfortranarray(pred), frame, "transcg") == expected


def test_missing_method_counts_as_skipped(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["a", "b"])
    for frame in ds:
        ev.add("a", frame, frame.gt)
    ev.add("b", ds[0], ds[0].gt)
    s = ev.summary()["methods"]
    assert s["a"]["skipped"] == 0 and s["b"]["skipped"] == len(ds) - 1
    assert s["b"]["skipped_frames"][0]["message"].endswith("no prediction added for method b")
    with pytest.raises(hdc_eval.MetricsError, match="added twice"):
        ev.add("a", ds[0], ds[0].gt)
    with pytest.raises(hdc_eval.MetricsError, match="unknown method 'c'"):
        ev.add("c", ds[0], ds[0].gt)


def test_protocols_print_their_parameters():
    names = hdc_eval.protocol_names()
    assert "transcg" in names and "cleargrasp" in names
    for name in names:
        p = hdc_eval.protocol(name)
        text = repr(p)
        assert text.startswith(f"Protocol(name='{name}'")
        for key, value in p.to_dict().items():
            assert f"{key}=" in text
            assert getattr(p, key) == value
        assert hdc_eval.Protocol.from_dict(p.to_dict()) == p
    t = hdc_eval.protocol("transcg")
    assert (t.score_width, t.score_height, t.gt_min_depth, t.gt_max_depth) == (320, 240, 0.3, 1.5)
    assert hdc_eval.protocol("transcg", thresholds=[1.05, 1.1, 1.25]).thresholds == [1.05, 1.1, 1.25]
    with pytest.raises(hdc_eval.MetricsError):
        hdc_eval.protocol("no-such-protocol")
    with pytest.raises(hdc_eval.MetricsError, match="no parameter"):
        hdc_eval.protocol("transcg", no_such_field=1)
    with pytest.raises(AttributeError):
        t.no_such_field


@pytest.mark.parametrize("field, value", [("score_width", 0), ("valid_gt_min", -0.5),
                                          ("thresholds", [1.05, 1.1]), ("input_above_max", "wrap"),
                                          ("depth_bin_edges", [1.0, 0.5])])
def test_protocol_keyword_out_of_range_names_the_field(field, value):
    with pytest.raises(hdc_eval.MetricsError, match=field) as e:
        hdc_eval.protocol("transcg", **{field: value})
    assert isinstance(e.value, hdc_eval.Error)
    fields = hdc_eval.protocol("transcg").to_dict()
    fields[field] = value
    with pytest.raises(hdc_eval.MetricsError, match=field):
        hdc_eval.Protocol.from_dict(fields)


def test_protocol_keyword_that_json_cannot_hold_names_the_field():
    # NaN would pass every comparison; it never reaches the protocol as "no bound".
    with pytest.raises(hdc_eval.MetricsError, match="gt_max_depth = nan"):
        hdc_eval.protocol("transcg", gt_max_depth=float("nan"))
    with pytest.raises(hdc_eval.MetricsError, match="score_width"):
        hdc_eval.protocol("transcg", score_width=object())
    fields = hdc_eval.protocol("transcg").to_dict()
    fields["valid_gt_min"] = float("inf")
    with pytest.raises(hdc_eval.MetricsError, match="valid_gt_min = inf"):
        hdc_eval.Protocol.from_dict(fields)


def test_threads_add_concurrently(transcg_root):
    """add() and score() release the GIL; frames added from several threads aggregate exactly as
    added in order (the Evaluator orders frames by their dataset position)."""
    from concurrent.futures import ThreadPoolExecutor
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    frames = list(ds)
    preds = [biased_prediction(f, i) for i, f in enumerate(frames)]
    serial = hdc_eval.Evaluator("transcg", ["m"])
    for f, p in zip(frames, preds):
        serial.add("m", f, p)
    parallel = hdc_eval.Evaluator("transcg", ["m"])
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda fp: parallel.add("m", *fp), reversed(list(zip(frames, preds)))))
    a, b = serial.summary(), parallel.summary()
    a.pop("provenance"), b.pop("provenance")
    assert a == b


def extra_columns(row, header):
    return {k: (float(row[k]) if row[k] else None) for k in header}


@pytest.mark.parametrize("layout", ["transcg", "cleargrasp"])
def test_extra_metrics_match_cli(layout, transcg_root, cleargrasp_root, tmp_path):
    """score(..., extra_metrics=True, aligned=True) and the Evaluator give the main job's
    --extra-metrics --aligned values: per frame, in summary.json and in the written OUTDIR."""
    if layout == "transcg":
        root, ds = transcg_root, hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
        dataset_args = ["--dataset", "transcg", "--root", root, "--split", "all"]
    else:
        root, ds = cleargrasp_root, hdc_eval.ClearGrasp(cleargrasp_root, parts=("depth", "gt", "mask"))
        dataset_args = ["--dataset", "cleargrasp", "--root", root]
    preds_dir = str(tmp_path / "preds")
    preds = write_predictions(ds, preds_dir, 70)
    cli_out = str(tmp_path / "cli")
    run_cli(*dataset_args, "--pred", f"mine={preds_dir}", "--out", cli_out, "--no-report", "--threads", "2",
            "--extra-metrics", "--aligned")
    with open(os.path.join(cli_out, "per_frame.csv"), newline="") as f:
        reader = csv.DictReader(f)
        header = [c for c in reader.fieldnames if c.startswith(("bias", "chamfer", "normal_", "boundary_", "aligned_"))]
        rows = {(r["method"], r["frame_id"]): r for r in reader}
    assert "bias_mm" in header and "aligned_rmse" in header

    with open(os.path.join(cli_out, "summary.json")) as f:
        cli = json.load(f)
    ev = hdc_eval.Evaluator(cli["protocol"]["name"], ["mine"], extra_metrics=True, aligned=True)
    computed = 0
    for frame in ds:
        alone = hdc_eval.score(preds[frame.id], frame, None, extra_metrics=True, aligned=True)
        assert ev.add("mine", frame, preds[frame.id]) == alone
        expected = extra_columns(rows[("mine", frame.id)], header)
        assert {k: alone[k] for k in header} == expected, frame.id
        computed += alone["bias_mm"] is not None
        # Without the options: the headline values only, unchanged.
        plain = hdc_eval.score(preds[frame.id], frame)
        assert "bias_mm" not in plain and "extra_absent" not in plain
        assert {k: alone[k] for k in plain} == plain
    assert computed > 0
    assert same_method_summary(ev.summary()["methods"]["mine"], cli["methods"]["mine"])
    out = str(tmp_path / "py")
    ev.write(out)
    for name in ("per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl"):
        with open(os.path.join(out, name), "rb") as a, open(os.path.join(cli_out, name), "rb") as b:
            assert a.read() == b.read(), name
    with open(os.path.join(out, "run.json")) as f, open(os.path.join(cli_out, "run.json")) as g:
        assert json.load(f)["fingerprint"]["extra_metrics"] == json.load(g)["fingerprint"]["extra_metrics"]


def test_shifted_prediction_gives_its_bias_and_the_aligned_variant_removes_it(transcg_root):
    """A prediction 2 cm behind the GT: +20 mm bias; the scale/shift-aligned RMSE is ~0."""
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    frame = next(f for f in ds if hdc_eval.score(f.gt, f)["pixels"] > 100)
    pred = np.where(frame.gt > 0, frame.gt + 0.02, 0).astype(np.float32)
    s = hdc_eval.score(pred, frame, "transcg", aligned=True)
    assert s["bias_mm"] == pytest.approx(20.0, abs=0.01)
    assert s["rmse"] == pytest.approx(0.02, abs=1e-5)
    assert s["aligned_rmse"] < 1e-4
    assert "normal_mean_deg" in s


def test_prediction_of_another_shape_is_refused(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    frame = ds[0]
    with pytest.raises(hdc_eval.MetricsError, match=frame.id):
        hdc_eval.score(np.ones((3, 3), np.float32), frame)
    ev = hdc_eval.Evaluator("transcg", ["m"])
    with pytest.raises(hdc_eval.MetricsError, match="method m"):
        ev.add("m", frame, np.ones((7, 1000), np.float32))


def test_write_follows_the_output_folder_life_cycle(transcg_root, tmp_path):
    ds = hdc_eval.TransCG(transcg_root, split="test", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["mine"])
    for i, frame in enumerate(ds):
        ev.add("mine", frame, biased_prediction(frame, i))
    out = tmp_path / "py"
    ev.write(str(out))
    assert (out / "complete.json").exists()
    assert issubclass(hdc_eval.JobError, hdc_eval.Error)
    # Neither this Evaluator again nor another one replaces a finished folder silently.
    with pytest.raises(hdc_eval.JobError, match="restart=True"):
        ev.write(str(out))
    other = hdc_eval.Evaluator("transcg", ["theirs"])
    other.add("theirs", ds[0], biased_prediction(ds[0], 7))
    with pytest.raises(hdc_eval.JobError, match="differs in: methods"):
        other.write(str(out))
    other.write(str(out), restart=True)
    with open(out / "summary.json") as f:
        assert list(json.load(f)["methods"]) == ["theirs"]
    # A finished CLI OUTDIR is refused too; with restart its predictions and error maps go.
    cli_out = tmp_path / "cli"
    run_cli("--dataset", "transcg", "--root", transcg_root, "--method", "raw", "--out", cli_out,
            "--threads", "2")
    assert (cli_out / "error_maps").is_dir()
    with pytest.raises(hdc_eval.JobError):
        ev.write(str(cli_out))
    ev.write(str(cli_out), restart=True)
    assert not (cli_out / "error_maps").exists() and not (cli_out / "report.html").exists()
    with open(cli_out / "complete.json") as f:
        listed = {entry["path"] for entry in json.load(f)["files"]}
    assert listed == {"summary.json", "per_frame.csv", "summary.csv", "frames.csv",
                      "frame_scores.jsonl", "run.json"}


def test_method_names_that_would_share_files_are_refused():
    with pytest.raises(hdc_eval.MetricsError, match="share"):
        hdc_eval.Evaluator("transcg", ["a+b", "a-b"])
    with pytest.raises(hdc_eval.MetricsError, match="folder name"):
        hdc_eval.Evaluator("transcg", [".."])


def test_predictions_in_millimetres_warn_once_per_method(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="test", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["mm"])
    with pytest.warns(UserWarning, match="millimetres") as caught:
        for frame in ds:
            ev.add("mm", frame, (frame.gt * 1000.0).astype(np.float32))
    assert sum("wrong depth unit" in str(w.message) for w in caught) == 1
    check = ev.summary()["methods"]["mm"]["units_check"]
    assert check["frames"] == len(ds) and check["findings"] == {"x0.001": len(ds)}


def test_big_endian_arrays_are_read_by_value(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="test", parts=("depth", "gt", "mask"))
    frame = ds[0]
    pred = biased_prediction(frame, 3)
    expected = hdc_eval.score(pred, frame, "transcg")
    assert hdc_eval.score(pred.astype(">f4"), frame, "transcg") == expected
    assert hdc_eval.score(pred.astype(">f8"), frame, "transcg") == hdc_eval.score(
        pred.astype(np.float64), frame, "transcg")
    ev = hdc_eval.Evaluator("transcg", ["be"])
    assert ev.add("be", frame, pred.astype(">f4")) == expected


def test_protocol_overrides_are_checked_not_ignored():
    with pytest.raises(hdc_eval.MetricsError, match="min_depth: not a number"):
        hdc_eval.protocol("transcg", min_depth=float("nan"))
    with pytest.raises(hdc_eval.MetricsError, match="min_depth"):
        hdc_eval.protocol("transcg", min_depth=-1)
    with pytest.raises(hdc_eval.MetricsError, match="above max_depth"):
        hdc_eval.protocol("transcg", min_depth=1.2, max_depth=0.5)
    assert hdc_eval.protocol("transcg", max_depth=1.0).gt_max_depth == 1.0


def test_evaluator_outdir_equals_the_main_jobs(transcg_root, tmp_path):
    """With kept predictions, Evaluator.write gives the main job's OUTDIR for the same frames
    and predictions: the same files (report, tables and error maps included), byte for byte,
    except where the two runs are described (the command, the date, and the method's kind and
    source: python here, a store there)."""
    ds = hdc_eval.TransCG(transcg_root, split="test")
    ev = hdc_eval.Evaluator("transcg", ["mine"], keep_predictions=True)
    for i, frame in enumerate(ds):
        ev.add("mine", frame, biased_prediction(frame, 40 + i))
    # The same folder name: the report names its plots after it.
    py_out = tmp_path / "py" / "out"
    ev.write(str(py_out))
    cli_out = tmp_path / "cli" / "out"
    run_cli("--dataset", "transcg", "--root", transcg_root, "--split", "test",
            "--pred", f"mine={py_out / 'predictions.h5'}", "--save-predictions",
            "--out", cli_out, "--threads", "2")

    def listing(out):
        with open(out / "complete.json") as f:
            return {e["path"]: e["bytes"] for e in json.load(f)["files"]}

    ours, theirs = listing(py_out), listing(cli_out)
    assert set(ours) == set(theirs)
    assert "report.html" in ours and any(p.startswith("error_maps/") for p in ours)
    described = {"summary.json", "run.json", "report.html"}
    for path in sorted(set(ours) - described):
        assert (py_out / path).read_bytes() == (cli_out / path).read_bytes(), path

    def without_description(j):
        if isinstance(j, dict):
            return {k: without_description(v) for k, v in j.items()
                    if k not in ("command", "date", "kind", "source", "file")}
        if isinstance(j, list):
            return [without_description(v) for v in j]
        return j

    for name in ("summary.json", "run.json"):
        a = json.loads((py_out / name).read_text())
        b = json.loads((cli_out / name).read_text())
        assert without_description(a) == without_description(b), name
    # report.html differs only in the rows that say where and when each run was made.
    a = (py_out / "report.html").read_text().splitlines()
    b = (cli_out / "report.html").read_text().splitlines()
    assert len(a) == len(b)
    rows = ("<tr><th>evaluation folder</th>", "<tr><th>date</th>", "<tr><th>command</th>")
    differing = [x for x, y in zip(a, b) if x != y]
    assert differing and all(x.startswith(rows) for x in differing), differing
    # Without kept predictions there is nothing to draw the error maps with.
    bare = hdc_eval.Evaluator("transcg", ["mine"])
    bare.add("mine", ds[0], biased_prediction(ds[0], 1))
    with pytest.raises(hdc_eval.JobError, match="keep_predictions=True"):
        bare.write(str(tmp_path / "bare"), report=True)
    bare.write(str(tmp_path / "bare"))
    assert not (tmp_path / "bare" / "report.html").exists()
