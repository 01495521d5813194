#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# k8s-validate.sh — offline validation of docker/k8s/*.yaml, no cluster and no network beyond npm:
# every document against the Kubernetes OpenAPI schema of its kind (npm kubernetes-models,
# pinned in tools/k8s-validate/package-lock.json), strictly (an unknown/misspelled field is an
# error: tools/k8s-validate/strict.mjs), plus the cross-object checks no schema makes
# (selectors, named ports, probe ports = --listen port, PDB vs replicas, grace period vs drain),
# then a self-test that breaks copies of the manifests and requires every break to be reported.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "k8s-validate: installing Debian's nodejs and npm"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
    --no-install-recommends nodejs npm >/dev/null
fi
cd tools/k8s-validate
if [ ! -d node_modules/kubernetes-models ] || [ package-lock.json -nt node_modules ]; then
  timeout 300 npm ci --no-audit --no-fund --loglevel=error
fi
cd "$REPO"
timeout 60 node tools/k8s-validate/validate.mjs --self-test docker/k8s/*.yaml
