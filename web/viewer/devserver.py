#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# File: web/viewer/devserver.py
#
# STAND-IN, for development and tests only, until kinematics-server has its own HTTP port
# (--http_listen). It serves what that port will: the viewer's static files at / and
# POST /v1/<Method> for every unary RPC of kinematics.v1.Kinematics, the request body protobuf
# JSON, the answer protobuf JSON (canonical: lowerCamelCase names, default values left out), an
# error a non-2xx HTTP status (the standard gRPC -> HTTP mapping) with the body {code, message}
# (code: the gRPC status code number). Each POST is forwarded to a real gRPC server.
#
# Debian's python3-grpcio, python3-grpc-tools and python3-protobuf; the message classes are
# generated at start from proto/ into a temporary folder. Loopback only.
#
#   /usr/bin/python3 web/viewer/devserver.py --grpc=127.0.0.1:50051 [--listen=127.0.0.1:8080]
#       [--root=web/viewer/dist] [--port_file=F]
# --listen=127.0.0.1:0 picks a free port; --port_file receives it once the server listens.

import argparse
import http.server
import json
import os
import posixpath
import shutil
import signal
import socketserver
import sys
import tempfile
import threading
import urllib.parse

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SERVICE = "kinematics.v1.Kinematics"
MAX_BODY = 64 << 20

# google.rpc.Code -> HTTP status, as google/rpc/code.proto and grpc-gateway map them.
HTTP_OF_CODE = {
    0: 200, 1: 499, 2: 500, 3: 400, 4: 504, 5: 404, 6: 409, 7: 403, 8: 429, 9: 400, 10: 409,
    11: 400, 12: 501, 13: 500, 14: 503, 15: 500, 16: 401,
}
CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8", ".json": "application/json", ".png": "image/png",
    ".txt": "text/plain; charset=utf-8", ".urdf": "application/xml", ".bvh": "text/plain; charset=utf-8",
}


def generate_stubs(proto_dir, out_dir):
    from grpc_tools import protoc
    includes = [proto_dir]
    try:
        import pkg_resources
        includes.append(pkg_resources.resource_filename("grpc_tools", "_proto"))
    except Exception:
        pass
    includes.append("/usr/include")  # libprotobuf-dev's well-known types
    args = ["grpc_tools.protoc"] + ["-I" + i for i in includes if os.path.isdir(i)] + [
        "--python_out=" + out_dir, os.path.join(proto_dir, "kinematics", "v1", "kinematics.proto")]
    if protoc.main(args) != 0:
        raise RuntimeError("grpc_tools.protoc failed: " + " ".join(args))
    sys.path.insert(0, out_dir)


class Gateway:
    """The unary methods of the service, each a JSON -> JSON callable over one gRPC channel."""

    def __init__(self, target, timeout_s):
        import grpc
        from google.protobuf import json_format
        from kinematics.v1 import kinematics_pb2
        self.grpc = grpc
        self.json_format = json_format
        self.timeout_s = timeout_s
        self.channel = grpc.insecure_channel(target)
        service = kinematics_pb2.DESCRIPTOR.services_by_name["Kinematics"]
        self.methods = {}
        for m in service.methods:
            if m.client_streaming or m.server_streaming:
                continue  # IkSession: no HTTP/JSON form
            req_cls = getattr(kinematics_pb2, m.input_type.name)
            resp_cls = getattr(kinematics_pb2, m.output_type.name)
            stub = self.channel.unary_unary(
                "/%s/%s" % (SERVICE, m.name), request_serializer=req_cls.SerializeToString,
                response_deserializer=resp_cls.FromString)
            self.methods[m.name] = (req_cls, stub)

    def call(self, method, body):
        """Returns (http_status, json_dict)."""
        if method not in self.methods:
            return 404, {"code": 12, "message": "no unary method %s in %s" % (method, SERVICE)}
        req_cls, stub = self.methods[method]
        request = req_cls()
        try:
            self.json_format.Parse(body.decode("utf-8") if body else "{}", request)
        except (self.json_format.ParseError, UnicodeDecodeError, ValueError) as e:
            return 400, {"code": 3, "message": "request is not a %s in JSON: %s" % (
                req_cls.DESCRIPTOR.full_name, e)}
        try:
            response = stub(request, timeout=self.timeout_s)
        except self.grpc.RpcError as e:
            code = e.code().value[0]
            return HTTP_OF_CODE.get(code, 500), {"code": code, "message": e.details() or ""}
        return 200, self.json_format.MessageToDict(response)


class Handler(http.server.BaseHTTPRequestHandler):
    server_version = "kinematics-viewer-devserver"
    protocol_version = "HTTP/1.1"
    disable_nagle_algorithm = True  # headers and body are two writes: no 40 ms delayed-ACK stall

    def log_message(self, fmt, *args):
        if self.server.verbose:
            sys.stderr.write("devserver: " + (fmt % args) + "\n")

    def send(self, status, body, content_type):
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def send_json(self, status, obj):
        self.send(status, json.dumps(obj).encode("utf-8"), "application/json")

    def do_POST(self):
        path = urllib.parse.urlsplit(self.path).path
        if not path.startswith("/v1/"):
            return self.send_json(404, {"code": 5, "message": "POST only to /v1/<Method>"})
        length = int(self.headers.get("Content-Length") or 0)
        if length > MAX_BODY:
            return self.send_json(413, {"code": 8, "message": "request larger than %d bytes" % MAX_BODY})
        body = self.rfile.read(length) if length else b""
        status, obj = self.server.gateway.call(path[len("/v1/"):], body)
        self.send_json(status, obj)

    def do_GET(self):
        path = posixpath.normpath(urllib.parse.unquote(urllib.parse.urlsplit(self.path).path))
        parts = [p for p in path.split("/") if p and p not in (".", "..")]
        file = os.path.join(self.server.root, *parts) if parts else self.server.root
        if os.path.isdir(file):
            file = os.path.join(file, "index.html")
        if not os.path.isfile(file):
            return self.send(404, b"not found\n", "text/plain")
        with open(file, "rb") as f:
            data = f.read()
        ctype = CONTENT_TYPES.get(os.path.splitext(file)[1], "application/octet-stream")
        self.send(200, data, ctype)

    do_HEAD = do_GET


class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--grpc", required=True, help="the kinematics-server gRPC address, host:port")
    ap.add_argument("--listen", default="127.0.0.1:8080", help="loopback host:port (port 0: any)")
    ap.add_argument("--root", default=os.path.join(HERE, "dist"))
    ap.add_argument("--proto_dir", default=os.path.join(REPO, "proto"))
    ap.add_argument("--port_file", default="")
    ap.add_argument("--timeout_s", type=float, default=30.0)
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args()

    host, _, port = args.listen.rpartition(":")
    if host not in ("127.0.0.1", "localhost", "[::1]", "::1"):
        sys.exit("devserver: --listen must be a loopback address, not %r" % host)
    if not os.path.isfile(os.path.join(args.root, "index.html")):
        sys.exit("devserver: no index.html in %s (build it: cd web/viewer && npm ci && npm run build)"
                 % args.root)
    gen = tempfile.mkdtemp(prefix="kin-devserver-")
    try:
        generate_stubs(args.proto_dir, gen)
        gateway = Gateway(args.grpc, args.timeout_s)
        httpd = Server((host.strip("[]"), int(port)), Handler)
        httpd.gateway = gateway
        httpd.root = os.path.abspath(args.root)
        httpd.verbose = args.verbose
        bound = httpd.server_address[1]
        if args.port_file:
            tmp = args.port_file + ".tmp"
            with open(tmp, "w") as f:
                f.write("%d\n" % bound)
            os.replace(tmp, args.port_file)
        print("devserver: http://%s:%d/ -> gRPC %s (stand-in for --http_listen)"
              % (host, bound, args.grpc), file=sys.stderr, flush=True)
        signal.signal(signal.SIGTERM, lambda *_: threading.Thread(target=httpd.shutdown).start())
        try:
            httpd.serve_forever(poll_interval=0.2)
        except KeyboardInterrupt:
            pass
        httpd.server_close()
        gateway.channel.close()
    finally:
        shutil.rmtree(gen, ignore_errors=True)


if __name__ == "__main__":
    main()
