"""Running a sweep on Dask: flights flown once per (scenario, seed), runs cued in batches on the
workers, results streamed to Parquet as each batch finishes.

Output layout (``-o RESULTS.parquet`` is a Parquet dataset, a folder):

- ``RESULTS.parquet/runs/part-*.parquet``: one row per run (``run_id``, ``filter``, ``input``,
  ``platform``, each swept field by its dotted name, NaN where the run's filter does not read
  it, ``worker``, ``coham summary``'s whole-run measures, and ``config``: the run's full
  configuration as JSON); each part carries the sweep's provenance;
- ``RESULTS.parquet/onsets/part-*.parquet``: one row per run and G onset;
- ``RESULTS.parquet/flights/``: the flown logs (the cueing does not act on the aircraft, so one
  flight serves every configuration);
- ``RESULTS.parquet/sweep.json``: the specification and how the sweep was made.

Every part is written whole (temporary file, then rename) by the driver when its batch
completes, and names its runs; ``--resume`` reads the run ids already written and runs only the
others, so a sweep killed at any point loses at most the batches in flight and never holds a run
twice. A worker that dies mid-batch has its batch retried by Dask on another worker.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham import provenance
from coham.errors import CohamError, InputError
from coham.filters import reads
from coham.io import write_table, write_text
from coham.metrics import METRIC_KEYS, json_safe
from coham.sweep.spec import Run, Spec, expand, runs_for

#: Whole-run keys of ``coham summary`` kept per run besides :data:`METRIC_KEYS`.
EXTRA_KEYS = ("duration_s", "samples", "fault_samples")
ONSET_KEYS = ("t_start_s", "t_end_s", "t_peak_s", "peak_g_sim_g", *METRIC_KEYS)


def _flight_path(out: Path, name: str, seed: int) -> Path:
    return out / "flights" / f"{name}-seed{seed}.parquet"


def fly(spec: Spec, out: Path, progress: Callable[[str], None] | None = None) -> dict[str, Path]:
    """Fly each (scenario, seed) once (kept in ``out/flights``; reused when there) and return
    the log of every input by its key."""
    logs = {i: Path(i) for i in spec.inputs}
    for name, seed in spec.scenarios:
        path = _flight_path(out, name, seed)
        if not path.is_file():
            from coham.sim import fly as fly_scenario
            from coham.sim import load_scenario
            from coham.sim.flight import CUE_INPUTS

            if progress:
                progress(f"flying {name} seed {seed}")
            # Only what the cueing reads is logged (the flight is the same: coham.sim.fly).
            df, _ = fly_scenario(load_scenario(name), seed=seed, platform=spec.platform, columns=CUE_INPUTS)
            log = pd.DataFrame(
                {"t_s": df["t_s"], "nz_g": df["nz_pilot_g"], "stick_pitch_lbf": df["stick_pitch_lbf"]}
            )
            meta = provenance.make("flight", spec.platform, None, None, None, scenario=name, seed=seed)
            write_table(log, path, meta)
        logs[f"scenario:{name}:{seed}"] = path
    return logs


@lru_cache(maxsize=16)
def _log(path: str) -> pd.DataFrame:
    """A log, read once per worker process."""
    from coham.io import read_table

    return read_table(path)


@lru_cache(maxsize=16)
def _checked_log(path: str):
    """A log read and checked for the core once per worker process (as :func:`coham.cue` checks
    it: :func:`coham.logs.prepare_log` with its defaults)."""
    from coham.logs import prepare_log

    return prepare_log(_log(path), source=path)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"


#: Runs of one input cued per core call: bounds one call's memory (the summary's six columns
#: of 8 bytes per sample and run: 7 MB for 16 runs of the 9 360-sample example log). 16 to 64
#: cost the same per run on the project VM (4 is 20 % slower: the arm's half is shared less).
CUE_CHUNK = 16


def _rows(run: Run, s: dict[str, Any]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A run's row and onset rows from its summary."""
    row = {"run_id": run.run_id, "filter": run.filter, "input": run.input, "platform": run.platform}
    row.update(run.params)
    row.update(dict.fromkeys(run.not_read, float("nan")))  # swept fields its filter does not read
    row["worker"] = _worker_name()
    row.update({k: s[k] for k in (*METRIC_KEYS, *EXTRA_KEYS)})
    row["onsets"] = len(s["onsets"])
    row["config"] = json.dumps(run.config, sort_keys=True)  # the run's full config, to redo it
    onsets = [
        {"run_id": run.run_id, "onset": i, **{k: o[k] for k in ONSET_KEYS}} for i, o in enumerate(s["onsets"])
    ]
    return row, onsets


def run_one(run: Run, log_path: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Cue one run and summarise it: its row and its onset rows (the reference :func:`run_batch`
    is tested against)."""
    from coham.config import CueConfig
    from coham.cueing import cue
    from coham.metrics import summarize

    out = cue(_log(log_path), config=CueConfig.from_dict(run.config))
    row, onsets = _rows(run, summarize(out))
    if run.perception:
        from coham.perception import metrics, perceive_run

        p, _ = perceive_run(out, {"platform": {"name": run.platform, **run.config["platform"]}})
        row.update(metrics(p))
    return row, onsets


def _cue_many(runs: list[Run], log_path: str) -> list[tuple[dict[str, Any], list[dict[str, Any]]]]:
    """Runs of one input through the core's batch (:func:`coham.cueing.cue_batch`) and the
    vectorised summary: the same rows as :func:`run_one` (tested). Runs with perception
    measures ask the batch for the head-frame columns too."""
    from coham.cueing import SUMMARY_COLUMNS, cue_prepared
    from coham.metrics import summarize_runs

    perception = any(r.perception for r in runs)
    columns = SUMMARY_COLUMNS
    if perception:
        from coham.perception import PERCEIVE_COLUMNS

        columns = tuple(dict.fromkeys((*SUMMARY_COLUMNS, *PERCEIVE_COLUMNS)))
    # Each run's config is its full resolved dict (expand checked it in the core).
    b = cue_prepared(_checked_log(log_path), [r.config for r in runs], columns)
    summaries = summarize_runs(b.t_s, *(b.columns[c] for c in SUMMARY_COLUMNS), arm_group=b.arm_group)
    out = [_rows(r, s) for r, s in zip(runs, summaries, strict=True)]
    if perception:
        from coham.perception import metrics, perceive_run

        for i, (r, (row, _)) in enumerate(zip(runs, out, strict=True)):
            if r.perception:
                p, _ = perceive_run(b.frame(i), {"platform": {"name": r.platform, **r.config["platform"]}})
                row.update(metrics(p))
    return out


def run_batch(runs: list[Run], logs: dict[str, str]) -> tuple[list[dict], list[dict]]:
    """A task: every run of a batch (on a worker), in order. Runs of one input are cued
    together, :data:`CUE_CHUNK` at a time (those with perception measures apart from the
    others, which then skip the head-frame columns)."""
    results: dict[int, tuple[dict, list[dict]]] = {}
    groups: dict[tuple[str, bool], list[int]] = {}
    for i, r in enumerate(runs):
        groups.setdefault((r.input, r.perception), []).append(i)
    for (inp, _), idx in groups.items():
        for k in range(0, len(idx), CUE_CHUNK):
            chunk = idx[k : k + CUE_CHUNK]
            results.update(zip(chunk, _cue_many([runs[i] for i in chunk], logs[inp]), strict=True))
    rows, onsets = [], []
    for i in range(len(runs)):
        row, ons = results[i]
        rows.append(row)
        onsets.extend(ons)
    return rows, onsets


def done_ids(out: Path) -> set[str]:
    """Run ids already in the results."""
    parts = sorted((out / "runs").glob("part-*.parquet"))
    if not parts:
        return set()
    return set(pd.read_parquet(out / "runs", columns=["run_id"])["run_id"])


def read_results(out: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The runs table and the onsets table of a sweep, sorted by run id (and onset)."""
    out = Path(out)
    if not (out / "runs").is_dir():
        raise InputError(f"{out}: not a sweep's results (no runs/ folder)")
    runs = pd.read_parquet(out / "runs").sort_values("run_id", kind="stable").reset_index(drop=True)
    onsets_dir = out / "onsets"
    ons = (
        pd.read_parquet(onsets_dir) if any(onsets_dir.glob("*.parquet")) else pd.DataFrame(columns=["run_id"])
    )
    if len(ons):
        # A sweep killed between a batch's two parts leaves its onsets without runs; resumed,
        # the batch may be regrouped: keep each run's onsets once, and only for runs present.
        ons = ons[ons["run_id"].isin(set(runs["run_id"]))].drop_duplicates(["run_id", "onset"])
        ons = ons.sort_values(["run_id", "onset"], kind="stable").reset_index(drop=True)
    return runs, ons


def _auto_batch(todo: list[Run], logs: dict[str, Path], n_workers: int) -> int:
    """Runs per task: about a second of work (the scheduler's overhead is about a millisecond
    per task), but at least four tasks per worker so the load spreads. Timed on 8 runs, after
    one that pays for reading the log."""
    str_logs = {k: str(p) for k, p in logs.items()}
    run_batch(todo[:1], str_logs)
    probe = todo[:8]
    t = time.perf_counter()
    run_batch(probe, str_logs)
    per_second = int(len(probe) / max(time.perf_counter() - t, 1e-3))
    spread = -(-len(todo) // (4 * n_workers))
    return max(1, min(1000, per_second, spread))


def _batches(runs: list[Run], size: int) -> list[list[Run]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def _client(scheduler: str | None, workers: int | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise CohamError(
            "sweeps run on Dask, which is not installed: pip install 'coham[sweep]' (make install does this)"
        ) from None
    if scheduler:
        return Client(scheduler, timeout="10s"), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def sweep(
    spec: Spec,
    out: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int | None = None,
    resume: bool = False,
    progress: Callable[[int, int, str], None] | None = None,
) -> dict[str, Any]:
    """Run ``spec`` into ``out``; returns counts (``runs``, ``skipped``, ``batches``,
    ``seconds``, ``batch_size``). ``progress(done, total, note)`` is called as batches finish."""
    out = Path(out)
    if out.exists() and not resume:
        raise InputError(f"{out}: exists; --resume extends it (only the runs not yet in it), or remove it")
    if out.exists() and not (out / "sweep.json").is_file():
        raise InputError(f"{out}: exists but is not a sweep's results; refusing to write into it")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    logs = fly(spec, out, (lambda note: progress(0, 1, note)) if progress else None)
    digests = {k: provenance.sha256_file(p) for k, p in logs.items()}
    runs = expand(spec, digests) if not spec.optuna_trials else []
    made = provenance.make("sweep", spec.platform, None)
    record = {
        "spec": json_safe(dataclasses.asdict(spec)),
        "version": made["version"],
        "created_utc": made["created_utc"],
        "inputs": {k: {"path": str(p), "sha256": digests[k]} for k, p in logs.items()},
        "runs": len(runs),
    }
    if resume and (out / "sweep.json").is_file():
        # An extended sweep keeps what the results already hold: the earlier inputs (their rows
        # stay and `sweep-report` needs them) and the earlier specifications.
        old = json.loads((out / "sweep.json").read_text())
        record["inputs"] = {**old.get("inputs", {}), **record["inputs"]}
        history = old.get("history", []) + [{"spec": old.get("spec"), "created_utc": old.get("created_utc")}]
        record["history"] = [h for h in history if h["spec"] != record["spec"]]
    write_text(json.dumps(record, indent=1), out / "sweep.json")
    if spec.optuna_trials:
        return _optimise(spec, out, logs, digests, record, scheduler, workers, resume, progress, t0)
    done = done_ids(out) if resume else set()
    todo = [r for r in runs if r.run_id not in done]
    if not todo:
        return {"runs": len(runs), "skipped": len(runs), "batches": 0, "seconds": 0.0, "batch_size": 0}
    meta = {"sweep": record["spec"], "version": record["version"], "created_utc": record["created_utc"]}
    client, cluster = _client(scheduler, workers)
    try:
        if batch_size is None:
            batch_size = _auto_batch(todo, logs, len(client.scheduler_info()["workers"]) or 1)
        str_logs = {k: str(p) for k, p in logs.items()}
        batches = _batches(todo, batch_size)
        from distributed import as_completed

        finished = 0
        # Each result is released once written, so the workers do not hold every batch's rows.
        for fut in as_completed(client.map(run_batch, batches, logs=str_logs, retries=3, pure=False)):
            rows, onsets = fut.result()
            fut.release()
            _write_batch(out, rows, onsets, meta)
            finished += len(rows)
            if progress:
                progress(finished, len(todo), f"{len(rows)} runs on {rows[0]['worker']}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return {
        "runs": len(runs),
        "skipped": len(runs) - len(todo),
        "batches": len(batches),
        "seconds": time.perf_counter() - t0,
        "batch_size": batch_size,
    }


def _write_batch(out: Path, rows: list[dict], onsets: list[dict], meta: dict) -> None:
    name = hashlib.sha256("".join(r["run_id"] for r in rows).encode()).hexdigest()[:16]
    if onsets:
        write_table(pd.DataFrame(onsets), out / "onsets" / f"part-{name}.parquet", meta)
    write_table(pd.DataFrame(rows), out / "runs" / f"part-{name}.parquet", meta)


def _optimise(spec, out, logs, digests, record, scheduler, workers, resume, progress, t0) -> dict[str, Any]:
    """Adaptive search ([optuna]): per filter, a multi-objective TPE study (Optuna) over the
    fields it reads, whose trials (one configuration on every input; objectives the means over
    the inputs) run as tasks on the Dask cluster, ``parallel`` at a time; a filter that reads
    none of the fields runs one trial, its defaults. Rows go to the results like a grid's, with
    the trial number; ``--resume`` tells the study the trials already there and goes on."""
    try:
        import optuna
    except ImportError:
        raise CohamError(
            "[optuna] needs Optuna: pip install 'coham[sweep]' (make install does this)"
        ) from None
    from distributed import as_completed

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    meta = {"sweep": record["spec"], "version": record["version"], "created_utc": record["created_utc"]}
    dists = {k: optuna.distributions.FloatDistribution(lo, hi) for k, (lo, hi) in spec.optuna_ranges.items()}
    existing = pd.read_parquet(out / "runs") if resume and done_ids(out) else pd.DataFrame()
    client, cluster = _client(scheduler, workers)
    str_logs = {k: str(p) for k, p in logs.items()}
    n_workers = len(client.scheduler_info()["workers"]) or 1
    parallel = spec.optuna_parallel or 2 * n_workers
    # Each filter searches the fields it reads; one that reads none has one configuration.
    searched = {f: {k: d for k, d in dists.items() if reads(f, k)} for f in spec.filters}
    trials = {f: spec.optuna_trials if searched[f] else 1 for f in spec.filters}
    total = sum(trials.values())
    finished = skipped = 0
    try:
        for filter in spec.filters:
            mine_dists = searched[filter]
            mine = existing[existing["filter"] == filter] if len(existing) else existing
            if len(mine) and "trial" not in mine.columns:
                raise InputError(f"{out}: holds a grid's runs, not an [optuna] search's; use another output")
            n_done = int(mine["trial"].nunique()) if len(mine) else 0
            # A resumed study draws from a stream of its own (seed + trials done), so it does
            # not ask again for the points of the first run's random start.
            study = optuna.create_study(
                directions=["minimize"] * len(spec.optuna_objectives),
                sampler=optuna.samplers.TPESampler(seed=spec.optuna_seed + n_done, multivariate=True),
            )
            number = 0
            if n_done:  # warm start: the trials already in the results
                for _, g in mine.groupby("trial", sort=True):
                    number = max(number, int(g["trial"].iloc[0]) + 1)
                    try:  # a trial of other fields or outside the present ranges informs nothing
                        values = [float(g[k].mean()) for k in spec.optuna_objectives]
                        params = {k: float(g[k].iloc[0]) for k in mine_dists}
                        trial = optuna.trial.create_trial(
                            params=params, distributions=mine_dists, values=values
                        )
                    except (KeyError, ValueError):
                        continue
                    study.add_trial(trial)
                skipped += n_done
            # `trials` counts the trials in the results: a gap a kill left is run again.
            target = number + max(0, trials[filter] - n_done)
            pending: dict[Any, Any] = {}
            futures = as_completed()
            while number < target or pending:
                while number < target and len(pending) < parallel:
                    trial = study.ask(mine_dists)
                    runs = runs_for(spec, filter, dict(trial.params), digests)
                    if len(mine) and set(r.run_id for r in runs) <= set(mine["run_id"]):
                        # The same configuration again: its values are known, nothing to run.
                        g = mine[mine["run_id"].isin([r.run_id for r in runs])]
                        study.tell(trial, [float(g[o].mean()) for o in spec.optuna_objectives])
                        number += 1
                        continue
                    fut = client.submit(run_batch, runs, str_logs, retries=3, pure=False)
                    pending[fut] = (trial, number)
                    futures.add(fut)
                    number += 1
                if not pending:
                    continue  # every trial asked was known already
                fut = next(futures)
                trial, k = pending.pop(fut)
                rows, onsets = fut.result()
                fut.release()
                for r in rows:
                    r["trial"] = k
                values = [float(np.mean([r[o] for r in rows])) for o in spec.optuna_objectives]
                study.tell(trial, values)
                _write_batch(out, rows, onsets, meta)
                finished += 1
                if progress:
                    progress(finished + skipped, total, f"{filter}: trial {k}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return {
        "runs": total,
        "skipped": skipped,
        "batches": finished,
        "seconds": time.perf_counter() - t0,
        "batch_size": 1,
    }


def redo(results: str | Path, run_ids: list[str], out_dir: str | Path) -> list[Path]:
    """Cue chosen runs of a sweep again, with Rocket Man on each of their inputs for
    reference, into ``out_dir`` as run files with provenance (for ``coham report``)."""
    from coham.config import CueConfig, default_config
    from coham.cueing import cue

    results, out_dir = Path(results), Path(out_dir)
    runs, _ = read_results(results)
    record = json.loads((results / "sweep.json").read_text())
    paths, refs = [], set()
    for rid in run_ids:
        hit = runs[runs["run_id"] == rid]
        if hit.empty:
            raise InputError(f"{results}: no run {rid!r}")
        row = hit.iloc[0]
        inp = record["inputs"][row["input"]]
        log = _log(inp["path"])
        cfg = CueConfig.from_dict(json.loads(row["config"]))
        swept = {k: row[k] for k in runs.columns if "." in k and pd.notna(row[k])}
        meta = provenance.make(
            row["filter"],
            row["platform"],
            cfg.to_dict(),
            inp["path"],
            None,
            sweep_run=rid,
            swept=json_safe(swept),
        )
        paths.append(write_table(cue(log, config=cfg), out_dir / f"{row['filter']}-{rid}.parquet", meta))
        if row["input"] not in refs:
            refs.add(row["input"])
            base = default_config(row["platform"], "rocketman")
            meta = provenance.make("rocketman", row["platform"], base.to_dict(), inp["path"], None)
            ref = out_dir / f"rocketman-{hashlib.sha256(row['input'].encode()).hexdigest()[:8]}.parquet"
            paths.insert(0, write_table(cue(log, config=base), ref, meta))
    return paths
