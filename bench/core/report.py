#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Runs kin-bench-core and prints a markdown table: ours vs Orocos KDL per chain, with ratios.

Usage: bench/core/report.py [--binary PATH] [--repetitions N] [-- extra benchmark args]

Times are CPU times (ns) per call; with N > 1 repetitions, the median of the N. Goals (issue 2):
our FK <= 0.2 x KDL's, our Jacobian <= 0.125 x KDL's, a 1000-joint FK <= 20 us.
Standard library only.
"""

import argparse
import json
import os
import shlex
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FK_GOAL = 0.2
JAC_GOAL = 0.125
TREE_GOAL_NS = 20000.0


def default_binary():
    for build in ("build", "build-core"):
        path = os.path.join(ROOT, build, "bin", "kin-bench-core")
        if os.path.exists(path):
            return path
    return os.path.join(ROOT, "build", "bin", "kin-bench-core")


def to_ns(value, unit):
    return value * {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]


def run(binary, repetitions, extra):
    cmd = [binary, "--benchmark_format=json"]
    if repetitions > 1:
        cmd += ["--benchmark_repetitions=%d" % repetitions,
                "--benchmark_report_aggregates_only=true"]
    cmd += extra
    # KDL's parser warnings go to stderr; the JSON report is stdout.
    proc = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                          universal_newlines=True)
    return cmd, json.loads(proc.stdout)


def collect(data, repetitions):
    """run_name -> (cpu ns, label), medians when repeated."""
    results = {}
    for b in data.get("benchmarks", []):
        if b.get("error_occurred"):
            results[b.get("run_name", b["name"])] = (None, b.get("error_message", "error"))
            continue
        if repetitions > 1:
            if b.get("run_type") != "aggregate" or b.get("aggregate_name") != "median":
                continue
        elif b.get("run_type") == "aggregate":
            continue
        name = b.get("run_name", b["name"])
        if "cpu_time" not in b:
            continue
        results[name] = (to_ns(b["cpu_time"], b.get("time_unit", "ns")), b.get("label", ""))
    return results


def fmt(ns):
    return "—" if ns is None else ("%.0f" % ns if ns >= 100 else "%.1f" % ns)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=default_binary())
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("extra", nargs="*", help="passed to the benchmark binary")
    args = parser.parse_args()
    cmd, data = run(args.binary, args.repetitions, args.extra)
    results = collect(data, args.repetitions)

    chains = {}
    for name, (ns, label) in results.items():
        parts = name.split("/")
        if parts[0] == "ChainBench" and len(parts) == 3:
            chains.setdefault(int(parts[2]), {"label": label})[parts[1]] = ns
            if ns is not None:
                chains[int(parts[2])]["label"] = label

    ctx = data.get("context", {})
    print("kin-bench-core, %s, %s CPUs at %s MHz, load average %s; CPU time per call in ns, "
          "%s." % (ctx.get("date", "?"), ctx.get("num_cpus", "?"), ctx.get("mhz_per_cpu", "?"),
                   ", ".join("%.2f" % x for x in ctx.get("load_avg", [])) or "?",
                   "median of %d repetitions" % args.repetitions if args.repetitions > 1
                   else "one run"))
    print()
    print("| chain | computation | ours (ns) | KDL (ns) | ratio | goal | met |")
    print("|---|---|---:|---:|---:|---:|:-:|")
    for idx in sorted(chains):
        c = chains[idx]
        rows = [
            ("FK, all frames vs KDL JntToCart(tip)", c.get("OursFk"), c.get("KdlFkTip"), FK_GOAL),
            ("FK, all frames vs KDL JntToCart(all segments)", c.get("OursFk"), c.get("KdlFkAll"),
             FK_GOAL),
            ("FK unchecked (IK hot path) vs KDL JntToCart(tip)", c.get("OursFkUnchecked"),
             c.get("KdlFkTip"), None),
            ("Jacobian of the tip vs KDL JntToJac", c.get("OursJacobian"), c.get("KdlJacobian"),
             JAC_GOAL),
        ]
        for what, ours, kdl, goal in rows:
            ratio = ours / kdl if ours is not None and kdl else None
            met = "" if goal is None or ratio is None else ("yes" if ratio <= goal else "no")
            print("| %s | %s | %s | %s | %s | %s | %s |" % (
                c["label"], what, fmt(ours), fmt(kdl),
                "—" if ratio is None else "%.3f" % ratio,
                "" if goal is None else "≤ %g" % goal, met))
    wholes = {}
    for name, (ns, label) in results.items():
        parts = name.split("/")
        if parts[0] == "WholeTreeBench" and len(parts) == 3:
            w = wholes.setdefault(int(parts[2]), {"label": label})
            w[parts[1]] = ns
            if ns is not None:
                w["label"] = label
    if wholes:
        print()
        print("| whole robot | Jacobian of one end frame, ours (ns) | KDL TreeJntToJac (ns) | ratio |"
              " ours FK of every frame (ns) |")
        print("|---|---:|---:|---:|---:|")
        for idx in sorted(wholes):
            w = wholes[idx]
            ours, kdl = w.get("OursJacobian"), w.get("KdlTreeJacobian")
            ratio = ours / kdl if ours is not None and kdl else None
            print("| %s | %s | %s | %s | %s |" % (w["label"], fmt(ours), fmt(kdl),
                                                "—" if ratio is None else "%.3f" % ratio,
                                                fmt(w.get("OursFkAll"))))
    print()
    print("| random tree | joints | ours FK (ns) | ns per joint | goal | met |")
    print("|---|---|---:|---:|---:|:-:|")
    trees = []
    kinds = {"OursFk": "every joint type", "OursFkRevoluteOnly": "revolute only"}
    for name, (ns, _) in results.items():
        parts = name.split("/")
        if parts[0] == "TreeBench" and len(parts) >= 3 and parts[2].isdigit():
            trees.append((parts[1], int(parts[2]), ns))
    for kind, n, ns in sorted(trees):
        goal = n == 1000
        print("| %d joints | %s | %s | %s | %s | %s |" % (
            n, kinds.get(kind, kind), fmt(ns), "—" if ns is None else "%.1f" % (ns / n),
            "≤ 20000" if goal else "", ("yes" if ns is not None and ns <= TREE_GOAL_NS else "no")
            if goal else ""))
    fits = []
    for b in data.get("benchmarks", []):
        name = b.get("name", "")
        if name.startswith("TreeBench/") and name.endswith("_BigO"):
            fits.append("%s: %.1f ns x N (%s)" % (
                kinds.get(name.split("/")[1][:-len("_BigO")], name),
                to_ns(b["cpu_coefficient"], b.get("time_unit", "ns")), b.get("big_o", "")))
    if fits:
        print()
        print("Complexity fit (oN): " + "; ".join(fits) + ".")
    print()
    print("Produced by: `%s` (which ran `%s`)." % (
        " ".join(shlex.quote(c) for c in ["bench/core/report.py"] + sys.argv[1:]),
        " ".join(shlex.quote(c) for c in cmd)))


if __name__ == "__main__":
    main()
