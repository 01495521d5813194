# SPDX-License-Identifier: Apache-2.0
# File: clients/python/setup.py
#
# Builds the package's generated stubs: build_py runs grpc_tools.protoc (Debian's
# python3-grpc-tools) on the repository's proto files and writes the protobuf and gRPC modules
# of kinematics/v1 and grpc/health/v1 under kinematics_client/_generated/ in the build tree.
# Metadata lives in pyproject.toml.
#
# Where the protos are found, first match wins:
#   $KIN_PROTO_DIR, then clients/python/proto (a vendored copy), then ../../proto (the
#   repository's; pip 23 builds a local directory in place, so the relative path holds).
#
# One adjustment to what protoc writes:
#   The import lines are rewritten into the package ("from kinematics.v1 import" becomes
#     "from kinematics_client._generated.kinematics.v1 import"), so the stubs neither need a
#     top-level `kinematics` package nor shadow grpcio's own `grpc` package with grpc/health.
#     The proto file names registered in protobuf's descriptor pool stay the original ones.
#   (Debian 12's grpc_tools bundles libprotoc 3.5.1: the protos keep to the options it knows,
#   which is why they carry no ruby_package.)

import os
import re
import shutil
import subprocess
import sys
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
PROTOS = ["kinematics/v1/kinematics.proto", "grpc/health/v1/health.proto"]
# Python packages of the protos, and where they go inside kinematics_client.
PACKAGE_PREFIX = "kinematics_client._generated"
IMPORT_ROOTS = ["kinematics.v1", "grpc.health.v1"]


def find_proto_dir():
    candidates = []
    if os.environ.get("KIN_PROTO_DIR"):
        candidates.append(os.environ["KIN_PROTO_DIR"])
    candidates += [os.path.join(HERE, "proto"), os.path.join(HERE, "..", "..", "proto")]
    for c in candidates:
        if all(os.path.isfile(os.path.join(c, p)) for p in PROTOS):
            return os.path.abspath(c)
    raise RuntimeError(
        "kinematics_client: the proto files (%s) were not found in any of %s. Install from the "
        "repository's clients/python (pip builds it in place) or set KIN_PROTO_DIR."
        % (", ".join(PROTOS), ", ".join(os.path.abspath(c) for c in candidates)))


def well_known_include():
    import grpc_tools
    d = os.path.join(os.path.dirname(grpc_tools.__file__), "_proto")
    return d if os.path.isdir(d) else None


def run_protoc(src_root, out_dir):
    includes = ["-I" + src_root]
    wk = well_known_include()
    if wk:
        includes.append("-I" + wk)
    cmd = [sys.executable, "-m", "grpc_tools.protoc"] + includes + [
        "--python_out=" + out_dir, "--grpc_python_out=" + out_dir] + PROTOS
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=src_root)
    if r.returncode != 0:
        raise RuntimeError("grpc_tools.protoc failed (%s):\n%s" % (" ".join(cmd), r.stderr))


def rewrite_imports(out_dir):
    for dirpath, _, files in os.walk(out_dir):
        for name in files:
            if not name.endswith(".py"):
                continue
            path = os.path.join(dirpath, name)
            with open(path, encoding="utf-8") as f:
                text = f.read()
            for root in IMPORT_ROOTS:
                text = re.sub(r"^from %s import " % re.escape(root),
                              "from %s.%s import " % (PACKAGE_PREFIX, root), text, flags=re.M)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)


def generate(target_package_dir, log):
    proto_dir = find_proto_dir()
    with tempfile.TemporaryDirectory(prefix="kin-pyclient-") as tmp:
        src_root = os.path.join(tmp, "proto")
        out_dir = os.path.join(tmp, "out")
        os.makedirs(out_dir)
        for p in PROTOS:
            os.makedirs(os.path.dirname(os.path.join(src_root, p)), exist_ok=True)
            shutil.copyfile(os.path.join(proto_dir, p), os.path.join(src_root, p))
        run_protoc(src_root, out_dir)
        rewrite_imports(out_dir)
        # Every directory of the generated tree is a regular package.
        for dirpath, _, files in os.walk(out_dir):
            if "__init__.py" not in files:
                with open(os.path.join(dirpath, "__init__.py"), "w") as f:
                    f.write("# Generated at build time from proto/ (setup.py); do not edit.\n")
        dest = os.path.join(target_package_dir, "_generated")
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(out_dir, dest)
    log("kinematics_client: stubs generated from %s into %s" % (proto_dir, dest))


class BuildPyWithStubs(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or getattr(self, "inplace", False):
            target = os.path.join(HERE, "src", "kinematics_client")
        else:
            target = os.path.join(self.build_lib, "kinematics_client")
        generate(target, self.announce_info)

    def announce_info(self, msg):
        self.announce(msg, level=2)
        print(msg, file=sys.stderr)


setup(cmdclass={"build_py": BuildPyWithStubs})
