#!/usr/bin/env python3
"""Markdown tables from `kin-ikbench --json` output (one JSON object per line) on stdin.

Protocol rows (the default mode) give the TRAC-IK tables of docs/ik.md; the rows of the other
modes (posture, priorities, sessions) and the protocol's error rows (a method that does not take
the request) give one table per mode with every field of its rows."""
import json
import sys

rows = []
for line in sys.stdin:
    line = line.strip()
    if line.startswith("{"):
        rows.append(json.loads(line))

protocol = [r for r in rows if r.get("bench", "protocol") == "protocol" and "error" not in r]
chains = []
for r in protocol:
    if r["chain"] not in chains:
        chains.append(r["chain"])


def cell(value):
    if value is None:
        return "-"
    if value is True:
        return "yes"
    if value is False:
        return "no"
    return str(value)


def protocol_table(select, title):
    sel = [r for r in protocol if select(r)]
    if not sel:
        return
    print(f"\n{title}\n")
    print("| chain | DOF | method | protocol | mode | samples | success % | mean µs (successes) "
          "| median µs | mean µs (all) | CPU µs (all) | max CPU µs | mean iterations "
          "| mean restarts |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for c in chains:
        for r in sel:
            if r["chain"] != c:
                continue
            print(f"| {r['chain']} | {r['dof']} | {r['method']} | {r.get('protocol', '-')} "
                  f"| {r['mode']} | {r['samples']} "
                  f"| {r['success_rate']:.2f} | {r['mean_us']:.1f} | {r['median_us']:.1f} "
                  f"| {r['mean_all_us']:.1f} | {r.get('cpu_mean_all_us', 0):.1f} "
                  f"| {r.get('cpu_max_us', 0):.0f} "
                  f"| {r['mean_iterations']:.1f} | {r['mean_restarts']:.2f} |")


def generic_table(sel, title):
    if not sel:
        return
    keys = [k for k in sel[0] if k != "bench"]
    for r in sel[1:]:
        keys += [k for k in r if k != "bench" and k not in keys]
    print(f"\n{title}\n")
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in sel:
        print("| " + " | ".join(cell(r.get(k)) for k in keys) + " |")


jac = ("damped_least_squares", "pseudoinverse")
protocol_table(lambda r: (r["method"] in jac or r["method"].startswith("kdl") or
                          r["method"] == "analytic_2link"),
               "Full pose (position + orientation, 1e-5 m / 1e-5 rad), free-axis and position:")
protocol_table(lambda r: r["method"] in ("jacobian_transpose", "ccd", "fabrik"),
               "jacobian_transpose, ccd, fabrik (pose and position-only):")
generic_table([r for r in rows if r.get("bench", "protocol") == "protocol" and "error" in r],
              "Requests a method refused (no row of figures):")
for mode in ("posture", "priorities", "sessions"):
    generic_table([r for r in rows if r.get("bench") == mode], f"Mode {mode}:")
