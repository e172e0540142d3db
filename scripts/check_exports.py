#!/usr/bin/env python3
"""Read FABCO's exports with the Python ecosystem's own libraries and check them.

  check_exports.py --dataset DIR --store S.sqlite3 [--model F.safetensors --probe F.json ...]

The dataset (LeRobot v3) is read with pyarrow and pandas: its schema, row counts, episode
index ranges, and fabco.feasibility against the store's w (read with sqlite3). Each
safetensors file is read with the `safetensors` package and run with numpy on the probe's
inputs; the outputs must match the Rust network's. Exits non-zero on the first mismatch.
"""

import argparse
import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq


def fail(msg):
    print(f"check_exports: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def check_dataset(root: Path, store: Path):
    info = json.loads((root / "meta/info.json").read_text())
    check(info["codebase_version"] == "v3.0", f"codebase_version {info['codebase_version']}")
    check(info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet", "data_path")
    data = pq.read_table(root / "data/chunk-000/file-000.parquet")
    schema = data.schema
    # Vectors are fixed-size float32 lists (the `datasets` library's Sequence(length=N)).
    for name, feat in info["features"].items():
        check(name in schema.names, f"data has no column {name}")
        t = schema.field(name).type
        n = feat["shape"][0]
        if n > 1:
            check(pa.types.is_fixed_size_list(t) and t.list_size == n, f"{name}: {t}, expected {n} values")
            check(t.value_type == pa.float32(), f"{name}: {t.value_type}")
        else:
            want = {"float32": pa.float32(), "int64": pa.int64(), "bool": pa.bool_()}[feat["dtype"]]
            check(t == want, f"{name}: {t}, expected {want}")
    check(data.num_rows == info["total_frames"], f"{data.num_rows} rows, info says {info['total_frames']}")
    # What LeRobot's policies take: every `observation*` / `action*` feature is a float (its
    # normaliser sees them all), the environment state is there for ACT and friends.
    for name, feat in info["features"].items():
        if name.startswith("observation") or name.startswith("action"):
            check(feat["dtype"] == "float32", f"{name} is {feat['dtype']}, a policy input or target must be float32")
    check(info["features"].get("observation.environment_state", {}).get("shape") == [7], "observation.environment_state")

    episodes = pd.read_parquet(root / "meta/episodes/chunk-000/file-000.parquet")
    check(len(episodes) == info["total_episodes"], "episode count")
    check(list(episodes["episode_index"]) == list(range(len(episodes))), "episode_index order")
    frames = data.select(["index", "episode_index", "frame_index", "timestamp", "fabco.feasibility"]).to_pandas()
    check(list(frames["index"]) == list(range(len(frames))), "index is not 0..N-1")
    for _, e in episodes.iterrows():
        rows = frames[frames["episode_index"] == e["episode_index"]]
        check(len(rows) == e["length"], f"episode {e['episode_index']}: {len(rows)} frames, length {e['length']}")
        check(rows["index"].min() == e["dataset_from_index"], "dataset_from_index")
        check(rows["index"].max() + 1 == e["dataset_to_index"], "dataset_to_index")
        check(list(rows["frame_index"]) == list(range(len(rows))), "frame_index")
        ts = rows["timestamp"].to_numpy()
        check(np.allclose(ts, np.arange(len(rows)) / info["fps"], atol=1e-6), "timestamp = frame_index / fps")
        check(list(e["tasks"]) == ["insert the pipette into the vial"], f"tasks {e['tasks']}")

    tasks = pd.read_parquet(root / "meta/tasks.parquet")
    check(tasks.index.name == "task", f"tasks index is {tasks.index.name!r}, expected 'task'")
    check(tasks.iloc[0]["task_index"] == 0, "task_index")

    stats = json.loads((root / "meta/stats.json").read_text())
    for name in info["features"]:
        for key in ["min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"]:
            check(key in stats[name], f"stats.json: {name} has no {key}")
        check(stats[name]["count"] == [info["total_frames"]], f"stats count of {name}")
    w_all = data.column("fabco.feasibility").to_numpy()
    check(abs(stats["fabco.feasibility"]["mean"][0] - float(np.mean(w_all.astype(np.float64)))) < 1e-9, "mean w")
    check(abs(stats["fabco.feasibility"]["q50"][0] - float(np.quantile(w_all.astype(np.float64), 0.5))) < 1e-9, "median w")

    # The ground truths: a smoke study's demonstrators are synthetic (every habit tag known: 0
    # clean or a habit's code) and its steps were judged against the bench's limits (0 or a
    # limit's code), never -1 ("not known"); the codes match the store's columns.
    truth = data.select(["fabco.habit", "fabco.infeasibility"]).to_pandas()
    check(truth["fabco.habit"].between(0, 6).all(), "fabco.habit outside 0..6 for synthetic demonstrators")
    check(truth["fabco.infeasibility"].between(0, 4).all(), "fabco.infeasibility outside 0..4 for judged steps")
    codes = {"workspace": 1, "rotation_limit": 2, "speed": 3, "acceleration": 4, "feasible": 0}
    db_truth = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    stored_codes = []
    for _, e in episodes.iterrows():
        stored_codes += [codes[r[0]] for r in db_truth.execute(
            "SELECT infeasibility FROM demonstration_steps WHERE demonstration_id = ? ORDER BY step",
            (int(e["store_demonstration_id"]),))]
    check(stored_codes == list(truth["fabco.infeasibility"]), "fabco.infeasibility differs from the store's steps")
    print(f"ground truths: {int((truth['fabco.infeasibility'] > 0).sum())} of {len(truth)} frames break a limit")

    # fabco.feasibility equals the store's w, step by step.
    db = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    worst = 0.0
    for _, e in episodes.iterrows():
        stored = np.array(
            [r[0] for r in db.execute(
                "SELECT w FROM demonstration_steps WHERE demonstration_id = ? ORDER BY step",
                (int(e["store_demonstration_id"]),))],
            dtype=np.float64)
        got = frames[frames["episode_index"] == e["episode_index"]]["fabco.feasibility"].to_numpy()
        check(len(stored) == len(got), f"episode {e['episode_index']}: store has {len(stored)} steps")
        check(np.array_equal(stored.astype(np.float32), got), f"episode {e['episode_index']}: w differs from the store")
        worst = max(worst, float(np.abs(stored - got.astype(np.float64)).max()))
        mean_w = db.execute("SELECT mean_w FROM demonstrations WHERE id = ?", (int(e["store_demonstration_id"]),)).fetchone()[0]
        check(abs(mean_w - e["mean_feasibility"]) < 1e-12, "mean_feasibility")
    accepted = db.execute("SELECT count(*) FROM demonstrations WHERE status IN ('accepted', 'redone')").fetchone()[0]
    check(accepted == len(episodes), f"{len(episodes)} episodes, the store has {accepted} accepted/redone attempts")
    print(f"dataset {root}: {len(episodes)} episodes, {data.num_rows} frames; schema, ranges and stats OK; "
          f"w equals the store (float32; max |store - file| {worst:.2e})")


def check_model(path: Path, probe_path: Path):
    from safetensors import safe_open
    from safetensors.numpy import load_file

    tensors = load_file(str(path))
    with safe_open(str(path), "np") as f:
        md = f.metadata()
    meta = json.loads(md["fabco.meta"])
    probe = json.loads(probe_path.read_text())
    layers = len([k for k in tensors if k.endswith(".weight")])
    x = np.array(probe["inputs"], dtype=np.float32).reshape(probe["rows"], -1)
    h = x
    for i in range(layers):
        h = h @ tensors[f"layers.{i}.weight"].T + tensors[f"layers.{i}.bias"]
        if i < layers - 1:
            h = np.maximum(h, 0)
        elif meta["mlp"]["sigmoid_output"]:
            h = 1 / (1 + np.exp(-h))
    rust = np.array(probe["outputs"], dtype=np.float32).reshape(h.shape)
    diff = float(np.abs(h - rust).max())
    check(diff < 1e-5, f"{path}: max |numpy - Rust| = {diff}")
    print(f"model {path} ({md['fabco.kind']}, {layers} layers): max |numpy - Rust| = {diff:.2e}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", type=Path, required=True)
    ap.add_argument("--store", type=Path, required=True)
    ap.add_argument("--model", type=Path, action="append", default=[])
    ap.add_argument("--probe", type=Path, action="append", default=[])
    a = ap.parse_args()
    check(len(a.model) == len(a.probe), "one --probe per --model")
    check_dataset(a.dataset, a.store)
    for m, p in zip(a.model, a.probe):
        check_model(m, p)


if __name__ == "__main__":
    main()
