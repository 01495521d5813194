# SPDX-License-Identifier: Apache-2.0
# File: clients/python/tests/support.py
#
# ServerProcess: the real kinematics-server on a free loopback port (--listen=127.0.0.1:0,
# --port_file), started with extra flags, waited for with a bounded loop, stopped with SIGTERM
# (then SIGKILL). Paths: KIN_SERVER_BIN (default /work/main/build/bin/kinematics-server, else the
# repository's build/bin), KIN_MODELS_DIR (default ../shared/models next to the repository).

import os
import signal
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def server_binary():
    env = os.environ.get("KIN_SERVER_BIN")
    if env:
        return env
    for c in (os.path.join(REPO, "build", "bin", "kinematics-server"),
              "/work/main/build/bin/kinematics-server"):
        if os.access(c, os.X_OK):
            return c
    return os.path.join(REPO, "build", "bin", "kinematics-server")


def models_dir():
    return os.environ.get("KIN_MODELS_DIR", os.path.join(REPO, "..", "shared", "models"))


class ServerProcess:
    START_TIMEOUT_S = 20.0

    def __init__(self, *flags):
        binary = server_binary()
        if not os.access(binary, os.X_OK):
            raise RuntimeError("no kinematics-server at %s (set KIN_SERVER_BIN)" % binary)
        self.dir = tempfile.TemporaryDirectory(prefix="kin-pyclient-test-")
        port_file = os.path.join(self.dir.name, "port")
        self.log_path = os.path.join(self.dir.name, "server.log")
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            [binary, "--listen=127.0.0.1:0", "--port_file=" + port_file, "--log_errors=false"]
            + list(flags), stdout=self._log, stderr=subprocess.STDOUT)
        self.port = None
        deadline = time.monotonic() + self.START_TIMEOUT_S
        while time.monotonic() < deadline:
            if os.path.exists(port_file):
                with open(port_file) as f:
                    text = f.read().strip()
                if text:
                    self.port = int(text)
                    break
            if self.proc.poll() is not None:
                break
            time.sleep(0.02)
        if self.port is None:
            self.stop()
            with open(self.log_path, errors="replace") as f:
                raise RuntimeError("kinematics-server did not report its port:\n" + f.read())
        self.address = "127.0.0.1:%d" % self.port

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._log.close()
        self.dir.cleanup()
        return self.proc.returncode
