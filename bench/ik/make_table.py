#!/usr/bin/env python3
"""Markdown tables from `kin-ikbench --json` output (one JSON object per line) on stdin."""
import json
import sys

rows = []
for line in sys.stdin:
    line = line.strip()
    if line.startswith("{"):
        rows.append(json.loads(line))

chains = []
for r in rows:
    if r["chain"] not in chains:
        chains.append(r["chain"])


def table(select, title):
    sel = [r for r in rows if select(r)]
    if not sel:
        return
    print(f"\n{title}\n")
    print("| chain | DOF | method | mode | samples | success % | mean µs (successes) | median µs "
          "| mean µs (all) | CPU µs (all) | max CPU µs | mean iterations | mean restarts |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c in chains:
        for r in sel:
            if r["chain"] != c:
                continue
            print(f"| {r['chain']} | {r['dof']} | {r['method']} | {r['mode']} | {r['samples']} "
                  f"| {r['success_rate']:.2f} | {r['mean_us']:.1f} | {r['median_us']:.1f} "
                  f"| {r['mean_all_us']:.1f} | {r.get('cpu_mean_all_us', 0):.1f} "
                  f"| {r.get('cpu_max_us', 0):.0f} "
                  f"| {r['mean_iterations']:.1f} | {r['mean_restarts']:.2f} |")


jac = ("damped_least_squares", "pseudoinverse")
table(lambda r: r["method"] in jac or r["method"].startswith("kdl") or
      r["method"] == "analytic_2link", "Full pose (position + orientation, 1e-5 m / 1e-5 rad):")
table(lambda r: r["method"] in ("jacobian_transpose", "ccd", "fabrik"),
      "jacobian_transpose, ccd, fabrik (pose and position-only):")
