#!/usr/bin/python3
"""A discrete-event model of demcal's MPI dispatch (uq/mpi_dispatch.cpp), from measured parts, to
predict the efficiency past the 2 cores these machines have.

The model: rank 0 holds the queue; W workers each run one task at a time. A worker's result reaches
rank 0 after the message latency m; rank 0 takes results one at a time in arrival order, hands the
worker its next task at once (it starts m later) and then stores the result (the commit, c seconds,
during which rank 0 takes no other result: the single writer). A Bayesian calibration is a sequence
of phases (replicates, the initial design, the adaptive rounds) with a barrier and a fit on rank 0
(f seconds) between them. Efficiency = sum of the task times / (W x wall).

Measured parts (all here, in one run):
  task times: the runs' wall_seconds in the database of the study that is modelled;
  m: from a one-worker MPI study of stand-in tasks (tests/simulators/hyperbolic.py), whose wall less
     the sum of its tasks is 2 m per task (nothing overlaps with one worker);
  c: `demcal ingest` of a batch plan's results, seconds per stored run;
  f: a calibration log's fit lines.

  bench/mpi_model.py [--demcal build/demcal] [--out bench/out/mpi_model] [--calibration LOG DB] [--as-ran DESIGN_CSV DB ...]

Checks the model against what 1 and 2 MPI workers measure here (a replicate study of 300-sphere
runs), then prints the predicted efficiency at W = 8, 64, 256 for a replicate study, a cov-study
and a Bayesian calibration, with what limits each. About 5 minutes on 2 cores.
"""
import argparse
import csv
import heapq
import json
import os
import random
import re
import shutil
import sqlite3
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MPI = ["mpiexec", "--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])


def simulate(phases, workers, m, c, fits=()):
    """Wall time of phases (lists of task durations, in dispatch order) on `workers` workers."""
    now = 0.0
    for k, tasks in enumerate(phases):
        free_at = [now] * workers           # when each worker can start (after a task message)
        queue = list(tasks)
        running = []                        # (finish time, worker)
        for w in range(min(workers, len(queue))):
            start = now + m * (w + 1)       # rank 0 sends the first tasks one after the other
            heapq.heappush(running, (start + queue.pop(0), w))
        writer = now                        # rank 0 busy until
        while running:
            done, w = heapq.heappop(running)
            got = max(done + m, writer)     # the result read once rank 0 is free
            if queue:
                heapq.heappush(running, (got + m + queue.pop(0), w))
            writer = got + c
        now = writer
        if k < len(fits):
            now += fits[k]
    return now


def efficiency(phases, workers, m, c, fits=()):
    total = sum(sum(p) for p in phases)
    return total / (workers * simulate(phases, workers, m, c, fits))


def run(cmd, **kw):
    t = time.time()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **kw)
    return time.time() - t


def task_times(db):
    with sqlite3.connect(db) as con:
        return [r[0] for r in con.execute("SELECT wall_seconds FROM runs ORDER BY rowid")]


def as_ran(design, db):
    """A calibration's phases (design.csv's round column, in order) with each run's wall time from its database."""
    with sqlite3.connect(db) as con:
        wall = dict(con.execute("SELECT run_key, wall_seconds FROM runs"))
    phases, last_round = [], None
    with open(design) as f:
        for row in csv.DictReader(f):
            if row["round"] != last_round:
                last_round = row["round"]
                phases.append([])
            phases[-1].append(sum(wall[k] for k in row["run_keys"].split(";") if k))
    return phases


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--demcal", default=os.path.join(ROOT, "build", "demcal"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "out", "mpi_model"))
    ap.add_argument("--calibration", nargs=2, metavar=("LOG", "DB"), default=None,
                    help="a `demcal calibrate --method bayes` log and its database, for the fit and task times "
                         "(default: the README's main job, run here)")
    ap.add_argument("--as-ran", nargs=2, action="append", default=[], metavar=("DESIGN_CSV", "DB"),
                    help="a calibration's design.csv and database: one more row with its phases and its runs' own times, "
                         "in their order (e.g. the main job at --batch 5 and at --batch 32); repeatable")
    a = ap.parse_args()
    shutil.rmtree(a.out, ignore_errors=True)
    os.makedirs(a.out)
    demcal = a.demcal
    standin = os.path.join(ROOT, "tests", "simulators", "hyperbolic.toml")
    startup = min(run(MPI + ["-n", "2", demcal, "--version"]) for _ in range(3))

    # m: one worker, 200 stand-in tasks.
    db = os.path.join(a.out, "m.sqlite")
    wall = run(MPI + ["-n", "2", demcal, "replicate", standin, "--seeds", "200", "--quiet", "--db", db,
                      "--out", os.path.join(a.out, "m")]) - startup
    t = task_times(db)
    m = max(0.0, (wall - sum(t)) / len(t) / 2)

    # c: ingest of 100 stand-in results.
    plan, db = os.path.join(a.out, "plan"), os.path.join(a.out, "c.sqlite")
    run([demcal, "replicate", standin, "--seeds", "100", "--quiet", "--db", db, "--out", os.path.join(a.out, "c"), "--plan", plan])
    run([demcal, "worker", plan, "--shards", "1", "--index", "0"])
    c = run([demcal, "ingest", plan, "--db", db]) / 100

    # The check: 1 and 2 workers, 16 runs of 300 spheres.
    checks = []
    for n in (2, 3):
        db = os.path.join(a.out, f"check{n}.sqlite")
        wall = run(MPI + ["-n", str(n), demcal, "replicate", os.path.join(ROOT, "experiments", "jimenez", "dense_calibration.toml"),
                          "--seeds", "16", "--set", "sample.particles=300",
                          "--set", "triaxial.final_axial_strain=0.03", "--quiet", "--db", db,
                          "--out", os.path.join(a.out, f"check{n}")]) - startup
        t = task_times(db)
        predicted = simulate([t], n - 1, m, c)
        checks.append({"workers": n - 1, "tasks": len(t), "task_seconds": sum(t), "measured_s": wall, "predicted_s": predicted})

    # A calibration's parts: the README's main job (its task times and fit times).
    if a.calibration:
        log, cal_db = a.calibration
    else:
        log, cal_db = os.path.join(a.out, "calibration.log"), os.path.join(a.out, "cal.sqlite")
        with open(log, "w") as f:
            subprocess.run([demcal, "calibrate", os.path.join(ROOT, "experiments", "jimenez", "dense_calibration.toml"),
                            "--db", cal_db, "--out", os.path.join(a.out, "cal"), "--predictive-runs", "0"],
                           cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=f)
    lines = open(log).read().splitlines()
    stamps = [(float(mm.group(1)), mm.group(2)) for mm in (re.match(r"\[\s*(\d+) s\] (\S+)", l) for l in lines) if mm]
    # The fit after each phase: from the phase's line to the fit's (the log has whole seconds; a
    # fit within the same second counts half of one).
    fits = [max(0.5, t1 - t0) for (t0, _), (t1, what1) in zip(stamps, stamps[1:]) if what1 == "fit"]
    cal_times = task_times(cal_db)
    rng = random.Random(1)
    draw = lambda k: [rng.choice(cal_times) for _ in range(k)]

    studies = {
        "replicate study, 256 runs of 1000 spheres": ([draw(256)], ()),
        # Sizes 1000 to 8000 spheres, 16 seeds each, a run's time taken as proportional to its spheres.
        "cov-study, sizes 1000-8000 x 16 seeds": ([[s / 1000 * x for s in (1000, 2000, 4000, 8000) for x in draw(16)]], ()),
        # replicates, the initial design, three rounds of 5; no fit after the replicates.
        "Bayesian calibration, the main job (20 + 20 + 3 x 5 runs)": ([draw(20), draw(20), draw(5), draw(5), draw(5)], [0.0] + fits[:4]),
    }
    for design, db in a.as_ran:
        phases = as_ran(design, db)
        studies[f"Bayesian calibration as it ran, {' + '.join(str(len(p)) for p in phases)} runs ({os.path.basename(os.path.dirname(os.path.abspath(design)))})"] = (
            phases, [0.0] + (fits + [fits[-1]] * len(phases))[:len(phases) - 1])
    table = []
    for name, (phases, f) in studies.items():
        row = {"study": name}
        for w in (2, 8, 64, 256):
            row[f"W{w}"] = efficiency(phases, w, m, c, f)
            row[f"W{w}_wall_s"] = simulate(phases, w, m, c, f)
            row[f"W{w}_runs"] = sum(len(p) for p in phases)
            # What limits it: the same without the writer's cost, and without the fits.
            row[f"W{w}_no_commit"] = efficiency(phases, w, m, 0.0, f)
            row[f"W{w}_no_fit"] = efficiency(phases, w, m, c, ())
        table.append(row)
    result = {"startup_s": startup, "message_s": m, "commit_s": c, "fits_s": fits[:4], "checks": checks, "predictions": table}
    with open(os.path.join(a.out, "model.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(f"measured: message {1e3 * m:.2f} ms, commit {1e3 * c:.1f} ms per run, fits {', '.join(f'{x:.1f}' for x in fits[:4])} s, "
          f"mpiexec start {startup:.2f} s (taken off the walls)")
    for k in checks:
        print(f"check, {k['workers']} worker(s), {k['tasks']} runs ({k['task_seconds']:.1f} s of tasks): measured {k['measured_s']:.2f} s, "
              f"model {k['predicted_s']:.2f} s ({k['predicted_s'] / k['measured_s'] - 1:+.1%})")
    print("| study | runs | wall at W = 8 / 64 / 256 (s) |")
    print("|---|---|---|")
    for r in table:
        print(f"| {r['study']} | {r['W8_runs']} | " + " / ".join(f"{r[f'W{w}_wall_s']:.1f}" for w in (8, 64, 256)) + " |")
    print("| study | W = 2 | 8 | 64 | 256 | at 256 without the commit | at 256 without the fits |")
    print("|---|---|---|---|---|---|---|")
    for r in table:
        print(f"| {r['study']} | " + " | ".join(f"{100 * r[f'W{w}']:.0f} %" for w in (2, 8, 64, 256)) +
              f" | {100 * r['W256_no_commit']:.0f} % | {100 * r['W256_no_fit']:.0f} % |")


if __name__ == "__main__":
    sys.exit(main())
