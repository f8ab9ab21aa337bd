#!/usr/bin/env python3
"""Least squares' honesty on a set of targets: of its 95 % intervals, how many cover the truth, how
many it flags (not identified or not converged), and how many miss while it calls them identified.

Reads the least_squares.csv that `pooled_coverage.py --least-squares` writes in each folder given.

    /usr/bin/python3 bench/calibration/least_squares_summary.py bench/out/gate30new/{loose,dense,dense20}
"""
import csv
import os
import sys

NAMES = {"material.friction_deg": ("friction", 1.0, "deg"), "material.young_pa": ("E", 1e6, "MPa")}


def rows(folder):
    with open(os.path.join(folder, "least_squares.csv")) as f:
        return list(csv.DictReader(f))


def line(label, rs, parameter):
    rs = [r for r in rs if r["parameter"] == parameter]
    name, scale, unit = NAMES.get(parameter, (parameter, 1.0, ""))
    covered = [r for r in rs if r["covered"] == "1"]
    flagged = [r for r in rs if not r["identification"].startswith("identified")]
    misses_called_identified = [r for r in rs if r["covered"] != "1" and r["identification"].startswith("identified")]
    identified = [r for r in rs if r["identification"].startswith("identified")]
    def width(sel):
        return f"{sum(2 * float(r['halfwidth95']) for r in sel) / len(sel) / scale:.2f} {unit}" if sel else "-"
    print(f"| {label} | {name} | {len(covered)} of {len(rs)} | {len(flagged)} | {len(misses_called_identified)} | "
          f"{width(rs)} | {width(identified)} |")


def main():
    folders = sys.argv[1:]
    if not folders:
        print(__doc__, file=sys.stderr)
        return 2
    print("| targets | parameter | 95 % intervals covering | flagged (not identified or not converged) | "
          "misses called identified | mean width, all | mean width, identified |")
    print("|---|---|---|---|---|---|---|")
    everything = []
    for folder in folders:
        rs = rows(folder)
        everything += rs
        for p in NAMES:
            line(os.path.basename(os.path.normpath(folder)), rs, p)
    if len(folders) > 1:
        for p in NAMES:
            line("all", everything, p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
