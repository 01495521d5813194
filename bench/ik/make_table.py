#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Markdown tables from `kin-ikbench --json` output (one JSON object per line) on stdin.

Protocol rows (the default mode) give the TRAC-IK tables of docs/ik.md, preceded by the chain API
next to the world + hand-locked protocol and the free-axis runs next to the full pose when the
rows hold them; the rows of the other
modes (posture, priorities, sessions) and the protocol's error rows (a method that does not take
the request) give one table per mode with every field of its rows. Rows of --mode analytic give
the closed-form tables of docs/ik-analytic-bench.md (6 DOF, 7 DOF, KDL with restarts, the chains
without a closed form, the failing samples)."""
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


def find(chain, method, protocol, mode):
    for r in protocol_rows_by_key.get((chain, method, protocol, mode), []):
        return r
    return None


protocol_rows_by_key = {}
for r in protocol:
    protocol_rows_by_key.setdefault((r["chain"], r["method"], r.get("protocol"), r["mode"]),
                                    []).append(r)


def side_by_side():
    """Chain API next to the world + hand-locked protocol, same method, mode and samples."""
    lines = []
    for (chain, method, proto, mode), found in protocol_rows_by_key.items():
        if proto != "chain":
            continue
        w = find(chain, method, "world", mode)
        if w is None:
            continue
        c = found[0]
        ratio = c["cpu_mean_all_us"] / w["cpu_mean_all_us"] if w["cpu_mean_all_us"] else 0.0
        lines.append(f"| {chain} | {c['dof']} | {method} | {mode} | {c['samples']} "
                     f"| {c['success_rate']:.2f} | {w['success_rate']:.2f} "
                     f"| {c['cpu_mean_all_us']:.1f} | {w['cpu_mean_all_us']:.1f} | {ratio:.2f} "
                     f"| {c['mean_iterations']:.1f} / {w['mean_iterations']:.1f} "
                     f"| {c.get('off_chain_moved', 0)} |")
    if not lines:
        return
    print("\nChain API (targets in the base frame, no locks) next to the world + hand-locked "
          "protocol:\n")
    print("| chain | DOF | method | mode | samples | success % chain API | success % world+locks "
          "| CPU µs chain API | CPU µs world+locks | CPU ratio chain/world "
          "| iterations chain / world | off-chain joints moved |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(lines))


def free_axis():
    """Free-axis (5-DOF) targets next to the full pose of the same chain and protocol."""
    lines = []
    for (chain, method, proto, mode), found in protocol_rows_by_key.items():
        if not mode.startswith("pose_free_") or proto != "chain":
            continue
        f = found[0]
        p = find(chain, method, proto, "pose")
        if p is None:
            continue
        ratio = f["cpu_mean_all_us"] / p["cpu_mean_all_us"] if p["cpu_mean_all_us"] else 0.0
        lines.append(f"| {chain} | {f['dof']} | {method} | {mode} | {f['samples']} "
                     f"| {p['success_rate']:.2f} | {f['success_rate']:.2f} "
                     f"| {p['cpu_mean_all_us']:.1f} | {f['cpu_mean_all_us']:.1f} | {ratio:.2f} "
                     f"| {p['mean_iterations']:.1f} / {f['mean_iterations']:.1f} "
                     f"| {p['cpu_max_us']:.0f} / {f['cpu_max_us']:.0f} |")
    if not lines:
        return
    print("\nFree axis next to the full pose (chain API, same samples):\n")
    print("| chain | DOF | method | free-axis mode | samples | success % pose | success % free axis "
          "| CPU µs pose | CPU µs free axis | CPU ratio free/pose | iterations pose / free "
          "| max CPU µs pose / free |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(lines))


side_by_side()
free_axis()
jac = ("damped_least_squares", "pseudoinverse")
protocol_table(lambda r: (r["method"] in jac or r["method"].startswith("kdl") or
                          r["method"] in ("analytic_2link", "analytic")),
               "Full pose (position + orientation, 1e-5 m / 1e-5 rad), free-axis and position:")
protocol_table(lambda r: r["method"] in ("jacobian_transpose", "ccd", "fabrik"),
               "jacobian_transpose, ccd, fabrik (pose and position-only):")
generic_table([r for r in rows if r.get("bench", "protocol") == "protocol" and "error" in r],
              "Requests a method refused (no row of figures):")
for mode in ("posture", "priorities", "sessions"):
    generic_table([r for r in rows if r.get("bench") == mode], f"Mode {mode}:")


def num(r, key, fmt):
    return "-" if r is None or r.get(key) is None else format(r[key], fmt)


def pct(r, key="success_rate"):
    return "-" if r is None or r.get(key) is None else f"{r[key]:.2f}"


def us(r, key="cpu_mean_us"):
    return "-" if r is None or r.get(key) is None else f"{r[key]:.1f}"


def analytic_tables():
    """--mode analytic: the closed form on 6-DOF chains, every solver of the same run side by
    side, the 7-DOF chains, KDL with restarts, the chains without a closed form, the failures."""
    arows = [r for r in rows if r.get("bench") == "analytic"]
    if not arows:
        return
    names = []
    for r in arows:
        if r["chain"] not in names:
            names.append(r["chain"])

    def get(chain, variant, **match):
        for r in arows:
            if r["chain"] == chain and r["variant"] == variant and all(
                    r.get(k) == v for k, v in match.items()):
                return r
        return None

    def cpu3(r, digits):
        f = f".{digits}f"
        return (f"{num(r, 'cpu_mean_us', f)} / {num(r, 'cpu_median_us', f)} "
                f"/ {num(r, 'cpu_p99_us', f)}")

    six, peers, seven, kdl_rr, none = [], [], [], [], []
    for c in names:
        d = get(c, "describe")
        a6, a7 = get(c, "analytic"), get(c, "analytic_7dof")
        dflt, it = get(c, "default", closed_form=True), get(c, "default", closed_form=False)
        lma, nr = get(c, "kdl_lma"), get(c, "kdl_nr_jl")
        a = a6 or a7
        if a6 is not None:
            geometry = a6["geometry"] + (" (reversed)" if a6.get("reversed") else "")
            goal_cpu = a6.get("goal_cpu")
            goals = ("success " + ("met" if a6.get("goal_success") else "**not met**") +
                     ("" if goal_cpu is None else
                      ", ≤ 5 µs " + ("met" if goal_cpu else "**not met**")))
            six.append(
                f"| {c} | {geometry} | {a6['samples']} | {pct(a6)} "
                f"| {pct(a6, 'all_verified_rate')} / {pct(a6, 'kdl_verified_rate')} "
                f"| {pct(a6, 'generating_found_rate')} "
                f"| {num(a6, 'solutions_mean', '.2f')} ({num(a6, 'distinct_mean', '.2f')}) "
                f"| {num(a6, 'solutions_min', 'd')}–{num(a6, 'solutions_max', 'd')} "
                f"| {num(a6, 'continuum', 'd')} | {cpu3(a6, 2)} | {goals} |")
        if a is not None:
            same = get(c, "numeric_count", budget="analytic_mean")
            fixed = get(c, "numeric_count", budget="fixed")
            if same is None or fixed is None:
                counts = "| not counted (7 DOF: a continuum) | not counted "
            else:
                counts = (
                    f"| {num(same, 'distinct_mean', '.2f')} in {num(same, 'budget_us', '.1f')} µs "
                    f"| {num(fixed, 'distinct_mean', '.2f')} in {num(fixed, 'budget_us', '.0f')} "
                    f"µs ({num(fixed, 'not_in_analytic', 'd')} / "
                    f"{num(fixed, 'missed_by_analytic', 'd')}) ")
            peers.append(
                f"| {c} | {a['dof']} | {num(a, 'cpu_mean_us', '.1f')} "
                f"/ {num(a, 'distinct_mean' if a6 else 'solutions_mean', '.2f')} " + counts +
                f"| {pct(dflt)} / {us(dflt)} / {pct(dflt, 'closed_form_share')} "
                f"| {pct(it)} / {us(it)} | {pct(lma)} / {us(lma)} | {pct(nr)} / {us(nr)} |")
        if a7 is not None:
            seven.append(
                f"| {c} | {a7.get('redundancy_classes', '-')} | {a7['redundancy_samples']} "
                f"| {a7['samples']} | {pct(a7)} | {pct(a7, 'all_verified_rate')} "
                f"| {num(a7, 'solutions_mean', '.1f')} | {num(a7, 'coverage_mean', '.3f')} "
                f"| {num(a7, 'nearest_distance_median', '.3f')} "
                f"({num(a7, 'nearest_distance_p90', '.3f')}) "
                f"| {num(a7, 'nearest_joint_median', '.3f')} | {pct(a7, 'near_rate')} "
                f"| {cpu3(a7, 1)} |")
        if a is None and d is not None:
            none.append(f"| {c} | {d.get('dof', '-')} | {d.get('geometry', '-')} "
                        f"| {d.get('reason') or d.get('error', '-')} "
                        f"| {d.get('solve_status', '-')} |")
        lrr, nrr = get(c, "kdl_lma_rr"), get(c, "kdl_nr_jl_rr")
        if lrr is not None:
            kdl_rr.append(f"| {c} | {lma['samples']} / {lrr['samples']} | {pct(lma)} / {us(lma)} "
                          f"| {num(lma, 'deviation_median', '.1e')} "
                          f"| {pct(lrr)} / {us(lrr)} | {num(lrr, 'deviation_median', '.1e')} "
                          f"| {pct(nr)} / {us(nr)} | {num(nr, 'deviation_median', '.1e')} "
                          f"| {pct(nrr)} / {us(nrr)} | {num(nrr, 'deviation_median', '.1e')} |")
    if six:
        print("\nClosed form, 6-DOF chains (success: at least one solution, every one verified by"
              " FK and within the limits, the generating configuration among them):\n")
        print("| chain | geometry | samples | success % | all verified % (our FK / KDL FK) "
              "| generating config found % | solutions mean (distinct) | solutions min–max "
              "| continuum | CPU µs mean / median / p99 | goals |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(six))
    if peers:
        print("\nThe same targets and seeds, every solver of the run (success % at the tolerance "
              "/ CPU µs per solve):\n")
        print("| chain | DOF | analytic: CPU µs / solutions "
              "| numeric, distinct solutions in the analytic's time "
              "| numeric, distinct in the fixed budget (not in analytic: > 1e-6 / > 1e-3) "
              "| default (closed_form): success % / CPU µs / % closed form "
              "| closed_form = false | KDL LMA | KDL NR_JL |")
        print("|---|---|---|---|---|---|---|---|---|")
        print("\n".join(peers))
    if seven:
        print("\nClosed form, 7-DOF chains (one joint sampled):\n")
        print("| chain | joint sampled, class of the other six: targets | values sampled "
              "| samples | success % | all verified % | solutions mean | self-motion coverage "
              "| nearest solution to the generating config, median (p90) "
              "| nearest, largest joint difference, median | within one sample spacing % "
              "| CPU µs mean / median / p99 |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(seven))
    if kdl_rr:
        print("\nKDL single shot and with random restarts (success %, CPU µs, median of the "
              "best deviation reached, m or rad):\n")
        print("| chain | samples (single / restarts) | kdl_lma | deviation | kdl_lma_rr | deviation "
              "| kdl_nr_jl | deviation | kdl_nr_jl_rr | deviation |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(kdl_rr))
    if none:
        print("\nChains without a closed form (DescribeChain's reason, what SolveIk answers):\n")
        print("| chain | DOF | geometry | reason | SolveIk analytic |")
        print("|---|---|---|---|---|")
        print("\n".join(none))
    generic_table([r for r in arows if r["variant"] in ("failure", "skipped")],
                  "Failing samples (at most 5 per chain) and skipped chains:")


analytic_tables()
