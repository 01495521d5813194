// SPDX-License-Identifier: Apache-2.0
// strict.mjs — unknown-field check (what `kubectl --validate=strict` and kubeconform -strict
// report): the compiled schemas of kubernetes-models accept extra properties, so a misspelled
// optional field (`readinesProbe:`) would pass them. The package's TypeScript declarations
// (*.d.ts) list every field of every type; this reads them and walks each document:
//   interface IX { "field"?: TYPE; ... }  with TYPE one of  IName (another declaration, resolved
//   through the file's imports), Array<TYPE>, { [key: string]: TYPE; }, or a scalar/union.
// A type it cannot resolve is not checked (reported by unknownFields as "unresolved ..." only
// when the document uses it — the self-test would notice a parser that resolves nothing).
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const MODELS_DIR = path.dirname(require.resolve("kubernetes-models/package.json"));
const NODE_MODULES = path.dirname(MODELS_DIR);

const fileCache = new Map();  // d.ts path -> { imports: Map(name -> path), types: Map(name -> decl) }

function stripComments(text) {
  return text.replace(/\/\*[\s\S]*?\*\//g, "").replace(/^\s*\/\/.*$/gm, "");
}

// Splits "a; b<c; d>; e { f; };" at the top-level semicolons.
function splitTop(body) {
  const out = [];
  let depth = 0, cur = "";
  for (const ch of body) {
    if (ch === "{" || ch === "<" || ch === "(") depth++;
    if (ch === "}" || ch === ">" || ch === ")") depth--;
    if (ch === ";" && depth === 0) { if (cur.trim()) out.push(cur.trim()); cur = ""; }
    else cur += ch;
  }
  if (cur.trim()) out.push(cur.trim());
  return out;
}

function resolveSpecifier(fromFile, spec) {
  let p;
  if (spec.startsWith(".")) p = path.resolve(path.dirname(fromFile), spec);
  else p = path.join(NODE_MODULES, spec);
  p = p.replace(/\.js$/, "");
  return `${p}.d.ts`;
}

function loadFile(file) {
  if (fileCache.has(file)) return fileCache.get(file);
  const entry = { imports: new Map(), types: new Map() };
  fileCache.set(file, entry);
  if (!fs.existsSync(file)) return entry;
  const text = stripComments(fs.readFileSync(file, "utf8"));
  for (const m of text.matchAll(/import\s*\{([^}]*)\}\s*from\s*"([^"]+)"/g))
    for (const name of m[1].split(",").map((s) => s.trim()).filter(Boolean))
      entry.imports.set(name, resolveSpecifier(file, m[2]));
  // export interface IX [extends ...] { ... }   (brace-matched body)
  for (const m of text.matchAll(/export interface (\w+)[^{]*\{/g)) {
    let depth = 1, i = m.index + m[0].length;
    const start = i;
    while (depth > 0 && i < text.length) { if (text[i] === "{") depth++; else if (text[i] === "}") depth--; i++; }
    const fields = new Map();
    for (const part of splitTop(text.slice(start, i - 1))) {
      const f = /^"([^"]+)"\??\s*:\s*([\s\S]+)$/.exec(part);
      if (f) fields.set(f[1], f[2].trim());
    }
    entry.types.set(m[1], { kind: "object", fields });
  }
  // export type IX = string | number;  -> scalar
  for (const m of text.matchAll(/export type (\w+)\s*=\s*([^;{]+);/g))
    if (!entry.types.has(m[1])) entry.types.set(m[1], { kind: "alias", type: m[2].trim() });
  // export type { IProbe as IIoK8sApiCoreV1Probe, ... }
  for (const m of text.matchAll(/export type \{([^}]*)\}/g))
    for (const pair of m[1].split(",")) {
      const a = /(\w+)\s+as\s+(\w+)/.exec(pair);
      if (a && !entry.types.has(a[2])) entry.types.set(a[2], { kind: "ref", file, name: a[1] });
    }
  return entry;
}

// -> { kind: "object", fields } | { kind: "scalar" } | { kind: "unresolved", name }
function resolveName(file, name, seen = 0) {
  if (seen > 20) return { kind: "unresolved", name };
  const entry = loadFile(file);
  const local = entry.types.get(name);
  if (local?.kind === "object") return local;
  if (local?.kind === "ref") return resolveName(local.file, local.name, seen + 1);
  if (local?.kind === "alias") return /^I\w+$/.test(local.type) ? resolveName(file, local.type, seen + 1) : { kind: "scalar" };
  if (entry.imports.has(name)) return resolveName(entry.imports.get(name), name, seen + 1);
  return { kind: "unresolved", name };
}

function walk(value, typeExpr, file, where, out) {
  if (value === null || typeof value !== "object") return;
  const t = typeExpr.trim();
  let m;
  if ((m = /^Array<([\s\S]+)>$/.exec(t))) {
    if (Array.isArray(value)) value.forEach((v, i) => walk(v, m[1], file, `${where}[${i}]`, out));
    return;
  }
  if ((m = /^\{\s*\[key: string\]:\s*([\s\S]+?);?\s*\}$/.exec(t))) {
    for (const [k, v] of Object.entries(value)) walk(v, m[1], file, `${where}.${k}`, out);
    return;
  }
  if (!/^I\w+$/.test(t)) return;  // string, number, literal unions: the schema checks those
  const decl = resolveName(file, t);
  if (decl.kind === "unresolved") { out.push(`${where}: type ${t} unresolved (not checked)`); return; }
  if (decl.kind !== "object") return;
  const declFile = declaringFile(file, t);
  for (const [k, v] of Object.entries(value)) {
    if (!decl.fields.has(k)) { out.push(`${where ? `${where}.` : ""}${k}: unknown field`); continue; }
    walk(v, decl.fields.get(k), declFile, where ? `${where}.${k}` : k, out);
  }
}

// The file whose imports the fields of type `name` (seen from `file`) are written against.
function declaringFile(file, name, seen = 0) {
  const entry = loadFile(file);
  const local = entry.types.get(name);
  if (local?.kind === "ref") return declaringFile(local.file, local.name, seen + 1);
  if (local) return file;
  if (entry.imports.has(name) && seen < 20) return declaringFile(entry.imports.get(name), name, seen + 1);
  return file;
}

// obj: a parsed document. Returns ["spec.template.spec.containers[0].readinesProbe: unknown field", ...]
export function unknownFields(obj) {
  const dir = obj.apiVersion === "v1" ? "v1" : obj.apiVersion;
  const file = path.join(MODELS_DIR, dir, `${obj.kind}.d.ts`);
  if (!fs.existsSync(file)) return [`no type declarations for ${obj.apiVersion} ${obj.kind}`];
  const out = [];
  walk(obj, `I${obj.kind}`, file, "", out);
  return out;
}
