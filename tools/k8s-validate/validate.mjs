// SPDX-License-Identifier: Apache-2.0
// validate.mjs — offline checks of the Kubernetes manifests (docker/k8s/*.yaml), for the parts
// that `podman kube play` does not emulate (Services, the PodDisruptionBudget, rolling updates,
// probes) as much as for the Deployment:
//   1. schema: every document is validated against the Kubernetes OpenAPI schema of its kind
//      (npm kubernetes-models: the API's schemas compiled into JSON-schema validators, no
//      network, no cluster), and strictly: a field the API does not know (a misspelling) is
//      reported too (strict.mjs, from the package's type declarations);
//   2. cross-object consistency, which no schema checks: selectors match the pod labels, the
//      Services' named targetPort exists, probe ports = the container port = the server's
//      --listen port, minAvailable < replicas, grace period > preStop + the server's drain, the
//      rolling update can make progress, --threads / --max_cache_mb fit the limits.
// Usage: node validate.mjs FILE.yaml...     node validate.mjs --self-test FILE.yaml...
//   --self-test: also breaks copies of the documents in memory and requires each break to be
//   reported (the checks cannot silently pass everything).
// Exit status 0 when every check passes.
import fs from "node:fs";
import path from "node:path";
import { parseAllDocuments } from "yaml";
import { Deployment } from "kubernetes-models/apps/v1";
import { PodDisruptionBudget } from "kubernetes-models/policy/v1";
import { Service, Pod, ConfigMap } from "kubernetes-models/v1";
import { HorizontalPodAutoscaler } from "kubernetes-models/autoscaling/v2";
import { unknownFields } from "./strict.mjs";

const MODELS = {
  "apps/v1/Deployment": Deployment,
  "policy/v1/PodDisruptionBudget": PodDisruptionBudget,
  "v1/Service": Service,
  "v1/Pod": Pod,
  "v1/ConfigMap": ConfigMap,
  "autoscaling/v2/HorizontalPodAutoscaler": HorizontalPodAutoscaler,
};

function load(files) {
  const docs = [];
  for (const file of files) {
    const text = fs.readFileSync(file, "utf8");
    for (const doc of parseAllDocuments(text)) {
      if (doc.errors.length) throw new Error(`${file}: YAML: ${doc.errors[0].message}`);
      const obj = doc.toJS();
      if (obj === null || obj === undefined) continue;  // empty document (comments only)
      docs.push({ file: path.basename(file), obj });
    }
  }
  return docs;
}

const label = (d) => `${d.file}: ${d.obj.kind}/${d.obj.metadata?.name}`;

function schemaProblems(d) {
  const key = `${d.obj.apiVersion}/${d.obj.kind}`;
  const Model = MODELS[key];
  if (!Model) return [`no schema known here for ${key} (add it to MODELS in validate.mjs)`];
  const out = unknownFields(d.obj).map((p) => `strict: ${p}`);
  try {
    new Model(d.obj).validate();
  } catch (e) {
    out.push(`schema: ${e.message}`);
  }
  return out;
}

// matchLabels-only selectors (what these manifests use); matchExpressions are reported.
function selects(selector, labels) {
  if (!selector) return false;
  if (selector.matchExpressions) return false;
  const want = selector.matchLabels ?? selector;  // a Service's selector is a plain map
  return Object.keys(want).length > 0 &&
    Object.entries(want).every(([k, v]) => labels?.[k] === v);
}

const flag = (args, name) => {
  const a = (args ?? []).find((s) => s.startsWith(`--${name}=`));
  return a === undefined ? undefined : a.slice(name.length + 3);
};

function cpuCores(q) {
  if (typeof q === "number") return q;
  const s = String(q);
  return s.endsWith("m") ? Number(s.slice(0, -1)) / 1000 : Number(s);
}

function mebibytes(q) {
  const m = /^(\d+)(Mi|Gi|Ki)?$/.exec(String(q));
  if (!m) return NaN;
  const n = Number(m[1]);
  return m[2] === "Gi" ? n * 1024 : m[2] === "Ki" ? n / 1024 : m[2] === "Mi" ? n : n / (1 << 20);
}

function crossProblems(docs) {
  const out = [];  // [label, problem]
  const deployments = docs.filter((d) => d.obj.kind === "Deployment");
  if (deployments.length === 0) out.push(["(all)", "no Deployment"]);
  for (const d of deployments) {
    const spec = d.obj.spec ?? {};
    const tpl = spec.template ?? {};
    const podLabels = tpl.metadata?.labels ?? {};
    if (!selects(spec.selector, podLabels))
      out.push([label(d), "spec.selector does not match the pod template's labels (the API refuses it)"]);
    const ru = spec.strategy?.rollingUpdate;
    if (spec.strategy?.type === "RollingUpdate" && ru &&
        String(ru.maxUnavailable ?? "25%").replace("%", "") === "0" &&
        String(ru.maxSurge ?? "25%").replace("%", "") === "0")
      out.push([label(d), "rollingUpdate: maxUnavailable and maxSurge both 0 (no progress possible)"]);
    for (const tsc of tpl.spec?.topologySpreadConstraints ?? [])
      if (!selects(tsc.labelSelector, podLabels))
        out.push([label(d), `topologySpreadConstraint ${tsc.topologyKey}: labelSelector does not select the pods`]);
    for (const c of tpl.spec?.containers ?? []) {
      const cl = `${label(d)} container ${c.name}`;
      // optional in the OpenAPI schema (for controllers that fill it in), required for a pod
      if (!c.image) out.push([cl, "no image (the API refuses a pod template without one)"]);
      const ports = (c.ports ?? []).map((p) => p.containerPort);
      const listen = flag(c.args, "listen");
      const listenPort = listen === undefined ? undefined : Number(listen.split(":").pop());
      if (listenPort !== undefined && !ports.includes(listenPort))
        out.push([cl, `--listen port ${listenPort} is not a containerPort (${ports.join(", ") || "none"})`]);
      for (const kind of ["startupProbe", "readinessProbe", "livenessProbe"]) {
        const p = c[kind];
        if (!p) { out.push([cl, `no ${kind}`]); continue; }
        const port = p.grpc?.port ?? p.tcpSocket?.port ?? p.httpGet?.port;
        if (p.exec) continue;
        if (!ports.includes(port) && !(c.ports ?? []).some((q) => q.name === port))
          out.push([cl, `${kind} port ${port} is not a containerPort`]);
        if (listenPort !== undefined && typeof port === "number" && port !== listenPort)
          out.push([cl, `${kind} port ${port} != the server's --listen port ${listenPort}`]);
      }
      const grace = tpl.spec?.terminationGracePeriodSeconds ?? 30;
      const sleep = c.lifecycle?.preStop?.exec?.command?.[0] === "sleep"
        ? Number(c.lifecycle.preStop.exec.command[1]) : 0;
      const drainS = Number(flag(c.args, "grace_period_ms") ?? 5000) / 1000;
      if (!(grace > sleep + drainS))
        out.push([cl, `terminationGracePeriodSeconds ${grace} <= preStop ${sleep} s + --grace_period_ms ${drainS} s (SIGKILL before the drain ends)`]);
      const threads = flag(c.args, "threads");
      const cpu = c.resources?.limits?.cpu;
      if (threads !== undefined && cpu !== undefined && Number(threads) > Math.max(1, Math.ceil(cpuCores(cpu))))
        out.push([cl, `--threads=${threads} > the CPU limit ${cpu}`]);
      const cacheMb = flag(c.args, "max_cache_mb");
      const mem = c.resources?.limits?.memory;
      if (cacheMb !== undefined && mem !== undefined && !(Number(cacheMb) < mebibytes(mem)))
        out.push([cl, `--max_cache_mb=${cacheMb} not below the memory limit ${mem}`]);
      if (!c.resources?.requests) out.push([cl, "no resource requests (the scheduler and an HPA need them)"]);
    }
  }
  const allPorts = deployments.flatMap((d) =>
    (d.obj.spec?.template?.spec?.containers ?? []).flatMap((c) => c.ports ?? []));
  for (const d of docs.filter((x) => x.obj.kind === "PodDisruptionBudget")) {
    const target = deployments.find((dep) => selects(d.obj.spec?.selector, dep.obj.spec?.template?.metadata?.labels));
    if (!target) { out.push([label(d), "selects no Deployment's pods"]); continue; }
    const min = d.obj.spec.minAvailable;
    const replicas = target.obj.spec.replicas ?? 1;
    if (typeof min === "number" && !(min < replicas))
      out.push([label(d), `minAvailable ${min} >= replicas ${replicas}: a node drain can never evict a pod`]);
  }
  for (const d of docs.filter((x) => x.obj.kind === "Service")) {
    const target = deployments.find((dep) => selects(d.obj.spec?.selector, dep.obj.spec?.template?.metadata?.labels));
    if (!target) { out.push([label(d), "selector selects no Deployment's pods (no endpoints)"]); continue; }
    for (const p of d.obj.spec.ports ?? []) {
      const t = p.targetPort ?? p.port;
      const ok = typeof t === "number" ? allPorts.some((q) => q.containerPort === t)
                                       : allPorts.some((q) => q.name === t);
      if (!ok) out.push([label(d), `port ${p.name ?? p.port}: targetPort ${t} is no containerPort (by name or number)`]);
    }
  }
  return out;
}

function check(docs) {
  const problems = [];
  for (const d of docs) for (const p of schemaProblems(d)) problems.push([label(d), p]);
  return problems.concat(crossProblems(docs));
}

// ---- main ------------------------------------------------------------------------------------
const argv = process.argv.slice(2);
const selfTest = argv[0] === "--self-test";
const files = selfTest ? argv.slice(1) : argv;
if (files.length === 0) {
  console.error("usage: node validate.mjs [--self-test] FILE.yaml...");
  process.exit(2);
}
const docs = load(files);
const problems = check(docs);
for (const d of docs) {
  const mine = problems.filter(([l]) => l === label(d) || l.startsWith(`${label(d)} `));
  console.log(`k8s-validate: ${mine.length ? "FAIL" : "ok  "} ${label(d)}`);
}
for (const [l, p] of problems) console.log(`k8s-validate:   ${l}: ${p}`);

let failed = problems.length ? 1 : 0;
let passed = problems.length ? 0 : 1;
if (selfTest) {
  // Each break must be found; they run on deep copies, one at a time.
  const dep = (ds) => ds.find((d) => d.obj.kind === "Deployment").obj;
  const ctr = (ds) => dep(ds).spec.template.spec.containers[0];
  const breaks = {
    "replicas as a string": (ds) => { dep(ds).spec.replicas = "3"; },
    "container without image": (ds) => { delete ctr(ds).image; },
    "unknown imagePullPolicy": (ds) => { ctr(ds).imagePullPolicy = "Sometimes"; },
    "grpc probe without port": (ds) => { delete ctr(ds).readinessProbe.grpc.port; },
    "cpu limit not a quantity": (ds) => { ctr(ds).resources.limits.cpu = "two"; },
    "selector misses the pods": (ds) => { dep(ds).spec.selector.matchLabels = { app: "other" }; },
    "probe on another port": (ds) => { ctr(ds).livenessProbe.grpc.port = 50052; },
    "server listens elsewhere": (ds) => {
      const c = ctr(ds); c.args = c.args.map((a) => a.startsWith("--listen=") ? "--listen=0.0.0.0:9" : a);
    },
    "grace shorter than the drain": (ds) => { dep(ds).spec.template.spec.terminationGracePeriodSeconds = 6; },
    "PDB minAvailable = replicas": (ds) => {
      ds.find((d) => d.obj.kind === "PodDisruptionBudget").obj.spec.minAvailable = dep(ds).spec.replicas;
    },
    "Service targetPort unknown": (ds) => { ds.find((d) => d.obj.kind === "Service").obj.spec.ports[0].targetPort = "no-such-port"; },
    "Service selects nothing": (ds) => { ds.find((d) => d.obj.kind === "Service").obj.spec.selector = { app: "x" }; },
    "misspelled readinessProbe": (ds) => {
      const c = ctr(ds); c.readinesProbe = c.readinessProbe; delete c.readinessProbe;
    },
    "unknown field deep in securityContext": (ds) => { ctr(ds).securityContext.capabilities.dropp = ["ALL"]; },
    "unknown field in a Service port": (ds) => { ds.find((d) => d.obj.kind === "Service").obj.spec.ports[0].targetport = 50051; },
    "PodDisruptionBudget schema: minAvailable object": (ds) => {
      ds.find((d) => d.obj.kind === "PodDisruptionBudget").obj.spec.minAvailable = { n: 2 };
    },
  };
  for (const [name, breakIt] of Object.entries(breaks)) {
    const copy = structuredClone(docs);
    breakIt(copy);
    const found = check(copy);
    if (found.length > 0) { passed++; console.log(`k8s-validate: self-test ok   ${name}: ${found[0][1]}`); }
    else { failed++; console.log(`k8s-validate: self-test FAIL ${name}: not reported`); }
  }
}
console.log(`k8s-validate: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
