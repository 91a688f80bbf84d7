#!/usr/bin/python3
"""Scoring throughput of the hdc_eval Python module in a plain Python loop, next to the main
job (`hdc-eval --method raw`) at the same thread count and the pure numpy + OpenCV loop of
tools/bench_metrics_python.py, on the same synthetic TransCG set (default: 40 frames at
1280x720, written by `hdc-eval synth`).

The module loop: for each frame of hdc_eval.TransCG(root, split="all", parts=(depth, gt, mask))
(at 1 thread decoded in the loop, ds[i]; at N > 1 threads N frames decode concurrently ahead of
the loop, ds.frames(ahead=N)), Evaluator.add("raw", frame, frame.depth), then
Evaluator.write(OUTDIR), timed from opening the dataset. The main job: decode + score of `raw`
(no RGB, no report) at --threads N, reported twice: its evaluation loop's own rate (its final
progress line; what the module loop is compared with) and the whole process (start-up, ~0.7 s
of it loading shared libraries, and writing OUTDIR included). Also frames per CPU-second, which a
shared machine disturbs less than the wall clock. Each figure is the best of --repeat runs.

Usage: PYTHONPATH=build/python /usr/bin/python3 tools/bench_python_module.py
       [--exe build/cli/hdc-eval] [--threads 1 2] [--repeat 3] [--root DIR] [--json]
"""
import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def cpu_model():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    except OSError:
        return "unknown"
    for line in out.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def cpu_seconds(who=resource.RUSAGE_SELF):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def module_loop(hdc_eval, root, threads, out, rgb=False):
    """(frames/s wall, frames per CPU-second) of the module loop."""
    t0, c0 = time.perf_counter(), cpu_seconds()
    ds = hdc_eval.TransCG(root, split="all", parts=("rgb", "depth", "gt", "mask") if rgb else ("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["raw"])
    frames = (ds[i] for i in range(len(ds))) if threads <= 1 else ds.frames(ahead=threads)
    for frame in frames:
        ev.add("raw", frame, frame.depth)
    ev.write(out)
    return len(ds) / (time.perf_counter() - t0), len(ds) / (cpu_seconds() - c0)


def cli_run(exe, root, threads, out):
    """(frames/s of the whole process, frames/s of its evaluation loop as its progress line
    reports it (without start-up and writing OUTDIR), frames per CPU-second of the process)."""
    t0, c0 = time.perf_counter(), cpu_seconds(resource.RUSAGE_CHILDREN)
    p = subprocess.run([exe, "--dataset", "transcg", "--root", root, "--split", "all", "--method", "raw",
                        "--threads", str(threads), "--out", out, "--no-report", "--restart"],
                       check=True, capture_output=True, text=True)
    seconds, cpu = time.perf_counter() - t0, cpu_seconds(resource.RUSAGE_CHILDREN) - c0
    with open(os.path.join(out, "summary.json")) as f:
        frames = json.load(f)["frames_total"]
    loop = [float(m) for m in re.findall(r"([0-9.]+) frames/s", p.stderr)]
    return frames / seconds, (loop[-1] if loop else float("nan")), frames / cpu


def numpy_loop(root, skip_rgb=False):
    p = subprocess.run([sys.executable, os.path.join(HERE, "bench_metrics_python.py"), root, "--split", "all",
                        "--json"] + (["--skip-rgb"] if skip_rgb else []), check=True, capture_output=True, text=True)
    return json.loads(p.stdout)["frames_per_second"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--exe", default=os.path.join(HERE, "..", "build", "cli", "hdc-eval"))
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--root", default=None, help="an existing TransCG-layout set (default: synthesise one)")
    ap.add_argument("--scenes", type=int, default=20, help="synthetic scenes (2 frames each, one perspective)")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=720)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import hdc_eval

    with tempfile.TemporaryDirectory() as tmp:
        root = args.root
        if root is None:
            root = os.path.join(tmp, "transcg")
            subprocess.run([args.exe, "synth", "--layout", "transcg", "--out", root, "--seed", "7",
                            "--scenes", str(args.scenes), "--perspectives", "1", "--width", str(args.width),
                            "--height", str(args.height)], check=True, capture_output=True)
        frames = len(hdc_eval.TransCG(root, split="all", parts=("depth", "gt", "mask")))
        module_loop(hdc_eval, root, 1, os.path.join(tmp, "warm"))  # warm the page cache
        result = {"cpu": cpu_model(), "frames": frames, "size": f"{args.width}x{args.height}", "threads": {}}
        numpy_fps = max(numpy_loop(root) for _ in range(args.repeat))
        result["numpy_cv2_fps"] = numpy_fps
        # Like for like without RGB: the numpy loop reading only what scoring needs, as the module loop does.
        numpy_no_rgb_fps = max(numpy_loop(root, skip_rgb=True) for _ in range(args.repeat))
        result["numpy_cv2_no_rgb_fps"] = numpy_no_rgb_fps
        # The numpy loop decodes RGB too (as the peer loaders do): the same work through the module.
        result["module_with_rgb_fps_1_thread"] = max(
            module_loop(hdc_eval, root, 1, os.path.join(tmp, "rgb"), rgb=True)[0] for _ in range(args.repeat))
        for t in args.threads:
            mod = [module_loop(hdc_eval, root, t, os.path.join(tmp, f"py{t}")) for _ in range(args.repeat)]
            cli = [cli_run(args.exe, root, t, os.path.join(tmp, f"out{t}")) for _ in range(args.repeat)]
            best = {"module_fps": max(m[0] for m in mod), "module_fps_per_cpu_s": max(m[1] for m in mod),
                    "cli_process_fps": max(c[0] for c in cli), "cli_loop_fps": max(c[1] for c in cli),
                    "cli_fps_per_cpu_s": max(c[2] for c in cli)}
            best["module_vs_cli_loop"] = best["module_fps"] / best["cli_loop_fps"]
            best["module_vs_cli_process"] = best["module_fps"] / best["cli_process_fps"]
            best["module_vs_numpy"] = best["module_fps"] / numpy_fps
            best["module_vs_numpy_no_rgb"] = best["module_fps"] / numpy_no_rgb_fps
            result["threads"][t] = best
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(f"CPU: {result['cpu']}; {frames} TransCG frames at {result['size']}; best of {args.repeat}")
    print(f"numpy+cv2 loop (tools/bench_metrics_python.py, 1 thread, decodes RGB too): {numpy_fps:.1f} frames/s; "
          f"module loop decoding RGB too, 1 thread: {result['module_with_rgb_fps_1_thread']:.1f} frames/s "
          f"({result['module_with_rgb_fps_1_thread'] / numpy_fps:.2f}x)")
    print(f"numpy+cv2 loop without RGB (--skip-rgb, 1 thread): {numpy_no_rgb_fps:.1f} frames/s")
    for t, r in result["threads"].items():
        print(f"threads {t}: module loop {r['module_fps']:.1f} frames/s ({r['module_fps_per_cpu_s']:.1f} per CPU-s); "
              f"hdc-eval main job: loop {r['cli_loop_fps']:.1f} frames/s, whole process {r['cli_process_fps']:.1f} "
              f"frames/s ({r['cli_fps_per_cpu_s']:.1f} per CPU-s) -> module {r['module_vs_cli_loop']:.2f}x the CLI's "
              f"loop, {r['module_vs_cli_process']:.2f}x its process, {r['module_vs_numpy']:.2f}x numpy+cv2, "
              f"{r['module_vs_numpy_no_rgb']:.2f}x numpy+cv2 without RGB")

if __name__ == "__main__":
    main()
