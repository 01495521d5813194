#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""doc-examples.py — runs the examples of README.md and docs/*.md and checks their output.

Run with Debian's /usr/bin/python3 (it has grpcio and protobuf for the Python examples), from
anywhere: the examples run with the repository root as their working directory.

    /usr/bin/python3 scripts/doc-examples.py [--build=build] [--only=sh,python,node] [FILE.md ...]

Which blocks are examples (decided by the fenced block's info string, its first word):
  * sh, bash, shell, console  -> run with bash -euo pipefail (console: lines starting "$ " are
                                  the commands, the other lines are their expected output);
  * python                    -> run with /usr/bin/python3;
  * js, node, javascript      -> run with node (skipped with a reason when node is absent, or
                                  with --only without node: scripts/node-test.sh runs them).
  Every other block (text, json, proto, cpp, yaml, diagrams ...) is not an example; a block
  with NO info string whose first line looks like a command ($ , build/bin/, scripts/, cmake,
  ninja, kinematics-cli, sudo, docker, kubectl, podman) is an error, so no example goes unrun
  silently. A block tagged ```text right after an example (only blank lines or markers between)
  is that example's expected standard output.

Markers, an HTML comment on the line(s) just before a block's opening fence:
  <!-- doc: skip REASON -->   the example is not run here; the summary lists it with REASON.
  <!-- doc: prelude -->       this python (or sh) block is not run alone: it is prepended to
                              every later block of the same language in the same file.
Expected output (```text [tolerance=X]): stdout is compared line by line after stripping
trailing spaces and trailing blank lines. A token `<any>` matches any run of non-blank
characters (also inside a token: `elapsed_ms=<any>`), `<...>` on a line of its own any
number of lines. With tolerance=X, numbers compare equal when |a - b| <= X (other text exactly).

The examples see KIN_SERVER=127.0.0.1:PORT, a kinematics-server (build/bin) this script starts
(KIN_HTTP=127.0.0.1:PORT: its HTTP port, for the curl / JSON examples)
on a free loopback port with its default preloads, and PATH with build/bin first. Exit status:
0 when every example run passed, 1 otherwise (the diff is printed), 77 when the server binary
is missing (ctest: skipped).
"""
import argparse
import difflib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHELL = {"sh", "bash", "shell", "console"}
PYTHON = {"python", "python3", "py"}
NODE = {"js", "node", "javascript"}
NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
# A block without an info string whose first line looks like a command is an error: tag it.
COMMANDISH = re.compile(r"^(\$ |build[-\w]*/bin/|scripts/|cmake |ninja |kinematics-cli |sudo |docker |kubectl |podman )")
MARK = re.compile(r"<!--\s*doc:\s*(skip|prelude)\b\s*(.*?)\s*-->")


class Block:
    def __init__(self, path, line, lang, info, body, marks):
        self.path, self.line, self.lang, self.info, self.body = path, line, lang, info, body
        self.skip = next((r for m, r in marks if m == "skip"), None)
        self.prelude = any(m == "prelude" for m, _ in marks)
        self.expected = None  # (info, text)
        self.untagged = False

    def where(self):
        return f"{os.path.relpath(self.path, REPO)}:{self.line}"


def parse(path):
    """Every fenced block of a Markdown file, with markers and the expected-output pairing."""
    lines = open(path, encoding="utf-8").read().split("\n")
    blocks, marks, i, text_since = [], [], 0, False
    while i < len(lines):
        m = re.match(r"^(\s*)(```+|~~~+)\s*(.*)$", lines[i])
        if not m:
            for mk in MARK.finditer(lines[i]):
                marks.append((mk.group(1), mk.group(2)))
            if lines[i].strip() and not MARK.search(lines[i]):
                marks, text_since = [], True
            i += 1
            continue
        indent, fence, info = m.group(1), m.group(2), m.group(3).strip()
        body, j = [], i + 1
        while j < len(lines) and not lines[j].strip().startswith(fence):
            body.append(lines[j][len(indent):] if lines[j].startswith(indent) else lines[j].lstrip())
            j += 1
        lang = info.split()[0].lower() if info else ""
        blk = Block(path, i + 1, lang, info, "\n".join(body) + "\n", marks)
        blk.after_text = text_since
        blocks.append(blk)
        marks, i, text_since = [], j + 1, False
    examples, prev_example, prev_end = [], None, -1
    for b in blocks:
        if (b.lang == "text" and not b.after_text and prev_example is not None
                and prev_example.expected is None):
            prev_example.expected = (b.info, b.body)
            prev_example = None
            continue
        if b.lang in SHELL | PYTHON | NODE:
            examples.append(b)
            prev_example = b
        else:
            prev_example = None
            first = next((l.strip() for l in b.body.split("\n") if l.strip()), "")
            if not b.lang and COMMANDISH.match(first):
                b.untagged = True
                examples.append(b)
    return examples


def console_split(body):
    """A console block: the commands ("$ " lines, "> " continuation) and the expected output."""
    cmds, out = [], []
    for ln in body.rstrip("\n").split("\n"):
        if ln.startswith("$ "):
            cmds.append(ln[2:])
        elif ln.startswith("> ") and cmds:
            cmds.append(ln[2:])
        else:
            out.append(ln)
    return "\n".join(cmds) + "\n", ("\n".join(out) + "\n") if any(o.strip() for o in out) else None


def norm(text):
    ls = [l.rstrip() for l in text.replace("\r\n", "\n").split("\n")]
    while ls and not ls[-1]:
        ls.pop()
    return ls


def line_match(exp, got, tol):
    etoks, gtoks = exp.split(), got.split()
    if "<any>" not in exp and tol is None:
        return exp == got
    if len(etoks) != len(gtoks):
        return False
    for e, g in zip(etoks, gtoks):
        if e == g or (e == "<any>") or (
                "<any>" in e and re.fullmatch(
                    r"\S+".join(re.escape(x) for x in e.split("<any>")), g)):
            continue
        if tol is None:
            return False
        en, gn = NUM.findall(e), NUM.findall(g)
        if not en or len(en) != len(gn) or NUM.sub("#", e) != NUM.sub("#", g):
            return False
        if any(abs(float(a) - float(b)) > tol for a, b in zip(en, gn)):
            return False
    return True


def compare(expected, got, tol):
    exp, out = norm(expected), norm(got)

    def rec(i, j):
        if i == len(exp):
            return j == len(out)
        if exp[i].strip() == "<...>":
            return any(rec(i + 1, k) for k in range(j, len(out) + 1))
        return j < len(out) and line_match(exp[i], out[j], tol) and rec(i + 1, j + 1)

    return rec(0, 0)


def start_server(build):
    binary = os.path.join(build, "bin", "kinematics-server")
    if not os.access(binary, os.X_OK):
        print(f"doc-examples: SKIP: no server at {binary} (ninja -C build kinematics-server)")
        sys.exit(77)
    tmp = tempfile.mkdtemp(prefix="doc-examples-")
    port_file = os.path.join(tmp, "port")
    http_port_file = os.path.join(tmp, "http_port")
    args = [binary, "--listen=127.0.0.1:0", f"--port_file={port_file}",
            "--http_listen=127.0.0.1:0", f"--http_port_file={http_port_file}"]
    log = open(os.path.join(tmp, "server.log"), "w")
    proc = subprocess.Popen(args, cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
    for _ in range(600):
        if os.path.exists(port_file) and open(port_file).read().strip():
            http = open(http_port_file).read().strip() if os.path.exists(http_port_file) else ""
            return proc, "127.0.0.1:" + open(port_file).read().strip(), "127.0.0.1:" + http, tmp
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.kill()
    print(open(os.path.join(tmp, "server.log")).read())
    sys.exit("doc-examples: the server did not start")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--build", default=os.path.join(REPO, "build"))
    ap.add_argument("--only", default="sh,python,node", help="languages to run: sh,python,node")
    ap.add_argument("--timeout", type=float, default=120)
    a = ap.parse_args()
    only = set(a.only.split(","))
    build = os.path.abspath(a.build)
    files = a.files or [os.path.join(REPO, "README.md")] + sorted(
        os.path.join(REPO, "docs", f) for f in os.listdir(os.path.join(REPO, "docs"))
        if f.endswith(".md"))
    node = shutil.which("node")
    proc, addr, http_addr, tmp = start_server(build)
    env = dict(os.environ, KIN_SERVER=addr, KIN_HTTP=http_addr,
               PATH=os.path.join(build, "bin") + os.pathsep + os.environ.get("PATH", ""))
    ran = passed = 0
    failed, skipped = [], []
    try:
        for path in files:
            preludes = {"sh": "", "python": "", "node": ""}
            for b in parse(os.path.abspath(path)):
                kind = "sh" if b.lang in SHELL else "python" if b.lang in PYTHON else "node"
                if b.prelude:
                    preludes[kind] += b.body
                    continue
                if b.skip is not None:
                    skipped.append((b, b.skip or "(no reason given)"))
                    continue
                if b.untagged:
                    print(f"[FAIL] {b.where()}: a command block without an info string "
                          "(tag it sh / console / python, or mark it <!-- doc: skip REASON -->)")
                    failed.append(b)
                    continue
                if kind not in only:
                    skipped.append((b, f"{kind}: not selected (--only={a.only})"
                                    + ("; run by scripts/node-test.sh" if kind == "node" else "")))
                    continue
                if kind == "node" and not node:
                    skipped.append((b, "node: not installed here (scripts/node-test.sh installs it)"))
                    continue
                if kind == "node" and not os.path.isdir(os.path.join(REPO, "clients/node/node_modules")):
                    skipped.append((b, "node: clients/node has no node_modules (scripts/node-test.sh runs npm ci, then these)"))
                    continue
                body, expected = b.body, b.expected
                if b.lang == "console":
                    body, out = console_split(b.body)
                    if out is not None and expected is None:
                        expected = ("text", out)
                code = preludes[kind] + body
                ext = {"sh": ".sh", "python": ".py", "node": ".js"}[kind]
                script = os.path.join(tmp, f"example{ran}{ext}")
                with open(script, "w") as f:
                    f.write(("set -euo pipefail\n" if kind == "sh" else "") + code)
                cmd = {"sh": ["bash", script], "python": ["/usr/bin/python3", script],
                       "node": [node or "node", "-"]}[kind]  # stdin: require() from the root
                ran += 1
                t0 = time.time()
                try:
                    r = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True,
                                       timeout=a.timeout,
                                       input=code if kind == "node" else None)
                    rc, out, err = r.returncode, r.stdout, r.stderr
                except subprocess.TimeoutExpired as e:
                    rc, out, err = "timeout", e.stdout or "", f"timed out after {a.timeout} s"
                    out = out.decode() if isinstance(out, bytes) else out
                why = None
                if rc != 0:
                    why = f"exit {rc}"
                elif expected is not None:
                    tm = re.search(r"tolerance=(\S+)", expected[0])
                    tol = float(tm.group(1)) if tm else None
                    if not compare(expected[1], out, tol):
                        why = "output differs from the doc" + (f" (tolerance {tol})" if tm else "")
                status = "ok" if why is None else "FAIL"
                print(f"[{status}] {b.where()} ({b.lang}, {time.time() - t0:.1f} s)"
                      + ("" if why is None else f": {why}"))
                if why is None:
                    passed += 1
                    continue
                failed.append(b)
                if expected is not None and rc == 0:
                    sys.stdout.writelines(difflib.unified_diff(
                        [l + "\n" for l in norm(expected[1])], [l + "\n" for l in norm(out)],
                        "doc", "got"))
                else:
                    print("  stdout:\n    " + "\n    ".join(norm(out)[-20:]))
                print("  stderr:\n    " + "\n    ".join(norm(err)[-20:]))
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
    print(f"doc-examples: ran {ran}, passed {passed}, failed {len(failed)}, "
          f"skipped {len(skipped)}")
    for b, reason in skipped:
        print(f"  skipped {b.where()} ({b.lang}): {reason}")
    for b in failed:
        print(f"  FAILED {b.where()} ({b.lang})")
    shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
