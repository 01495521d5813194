#!/usr/bin/env python3
"""Markdown tables from `kin-ikbench --json` output (one JSON object per line) on stdin.

Protocol rows (the default mode) give the TRAC-IK tables of docs/ik.md, preceded by the chain API
next to the world + hand-locked protocol and the free-axis runs next to the full pose when the
rows hold them; the rows of the other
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
                          r["method"] == "analytic_2link"),
               "Full pose (position + orientation, 1e-5 m / 1e-5 rad), free-axis and position:")
protocol_table(lambda r: r["method"] in ("jacobian_transpose", "ccd", "fabrik"),
               "jacobian_transpose, ccd, fabrik (pose and position-only):")
generic_table([r for r in rows if r.get("bench", "protocol") == "protocol" and "error" in r],
              "Requests a method refused (no row of figures):")
for mode in ("posture", "priorities", "sessions"):
    generic_table([r for r in rows if r.get("bench") == mode], f"Mode {mode}:")
