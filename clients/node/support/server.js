// SPDX-License-Identifier: Apache-2.0
// File: clients/node/support/server.js
//
// Starts a real kinematics-server binary on a free loopback port for the tests and stops it
// with SIGTERM. The binary: KIN_SERVER_BIN, else <repo>/build/bin/kinematics-server.

'use strict';

const { spawn } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');

const REPO = path.resolve(__dirname, '..', '..', '..');

function serverBinary() {
  return process.env.KIN_SERVER_BIN || path.join(REPO, 'build', 'bin', 'kinematics-server');
}

// modelsDir: KIN_MODELS_DIR, else the repository's ../shared/models (may not exist).
function modelsDir() {
  return process.env.KIN_MODELS_DIR || path.resolve(REPO, '..', 'shared', 'models');
}

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

// startServer: resolves to { address, port, process, log(), stop() } once the server wrote its
// port file (it does so after preloading, when health is SERVING). Rejects after timeoutMs.
async function startServer(extraArgs = [], timeoutMs = 30000) {
  const binary = serverBinary();
  if (!fs.existsSync(binary)) {
    throw new Error(`kinematics-server not found at ${binary} (build it, or set KIN_SERVER_BIN)`);
  }
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'kin-node-'));
  const portFile = path.join(dir, 'port');
  const child = spawn(binary,
    ['--listen=127.0.0.1:0', `--port_file=${portFile}`, '--threads=2', ...extraArgs],
    { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  const exited = new Promise((resolve) => {
    child.on('exit', (code, signal) => resolve({ code, signal }));
  });
  let exit = null;
  exited.then((e) => { exit = e; });

  const start = Date.now();
  for (;;) {
    if (exit) throw new Error(`kinematics-server exited early (${JSON.stringify(exit)}):\n${log}`);
    if (fs.existsSync(portFile)) {
      const port = parseInt(fs.readFileSync(portFile, 'utf8').trim(), 10);
      if (port > 0) {
        return {
          port,
          address: `127.0.0.1:${port}`,
          process: child,
          log: () => log,
          // stop: SIGTERM, resolves to the exit { code, signal } (SIGKILL after 10 s).
          async stop() {
            if (exit) return exit;
            child.kill('SIGTERM');
            const timer = setTimeout(() => child.kill('SIGKILL'), 10000);
            const e = await exited;
            clearTimeout(timer);
            fs.rmSync(dir, { recursive: true, force: true });
            return e;
          },
        };
      }
    }
    if (Date.now() - start > timeoutMs) {
      child.kill('SIGKILL');
      throw new Error(`kinematics-server did not serve within ${timeoutMs} ms:\n${log}`);
    }
    await sleep(50);
  }
}

module.exports = { startServer, modelsDir, serverBinary, REPO };
