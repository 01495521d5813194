# File: docker/Dockerfile
#
# The kinematics service image: kinematics-server and kinematics-cli on Debian 12 (bookworm).
# Stage "build" compiles with Debian's -dev packages; the runtime stage carries only Debian's
# runtime libraries, the two binaries and a few sample skeletons, and runs as a non-root user.
#
#   docker build -t kinematics:latest -f docker/Dockerfile .          (from the repository root)
#   docker run --rm -p 50051:50051 kinematics:latest
#   podman build --format docker --pull=never --network host -t kinematics:latest -f docker/Dockerfile .
#     (--format docker keeps the HEALTHCHECK: the OCI image format has none)
#
# The server listens on 0.0.0.0:50051 in the container, in plaintext (CMD below; override the
# CMD to pass other flags, e.g. --listen=0.0.0.0:50151 with --network host). The server refuses
# plaintext on a non-loopback address unless --plaintext is given, so the CMD says it: TLS is
# expected to be terminated in front of the container (mesh, ingress). For TLS in the
# container itself, replace --plaintext with --tls_cert / --tls_key (and --tls_client_ca). The HEALTHCHECK asks the
# standard grpc.health.v1 service through kinematics-cli at KIN_HEALTH_ADDR (set it when the
# port changes). SIGTERM: the server stops accepting, lets calls in flight finish within
# --grace_period_ms (default 5000) and exits 0.

# ---- build -----------------------------------------------------------------------------------
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive
# The project's own dependency list (the "serve" profile: compiler, CMake, Ninja, Eigen, Abseil,
# urdfdom, gRPC, Protobuf, OpenSSL). Its own layer: rebuilt only when deps.sh changes.
COPY scripts/deps.sh /tmp/deps.sh
RUN bash /tmp/deps.sh serve && rm -rf /var/lib/apt/lists/*

WORKDIR /src
# The whole source tree (.dockerignore drops .git, build directories, node_modules, docs): the
# CMake project decides what the two targets need, so new folders need no change here.
COPY . /src/
# Only the two binaries: no tests, no benchmarks (they need KDL, GTest, benchmark).
RUN cmake -S /src -B /src/build -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DKIN_BUILD_TESTS=OFF -DKIN_BUILD_BENCH=OFF -DKIN_BUILD_FUZZ=OFF \
 && ninja -C /src/build -j"$(nproc)" kinematics-server kinematics-cli \
 && strip --strip-unneeded /src/build/bin/kinematics-server /src/build/bin/kinematics-cli

# ---- runtime ---------------------------------------------------------------------------------
FROM debian:bookworm-slim
ENV DEBIAN_FRONTEND=noninteractive
# Exactly the shared libraries the binaries link (see `ldd`): gRPC C++ (with reflection),
# Protobuf, Abseil, urdfdom's model parser, console_bridge, OpenSSL's libcrypto.
RUN apt-get -o DPkg::Lock::Timeout=600 update -qq \
 && apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libabsl20220623 liburdfdom-model3.0 libconsole-bridge1.0 \
      libssl3 libcpp-httplib0.11 libprometheus-cpp-core1.0 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt/* /var/log/dpkg.log \
 && useradd --system --uid 10001 --user-group --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin kinematics

COPY --from=build /src/build/bin/kinematics-server /src/build/bin/kinematics-cli /usr/local/bin/
COPY docker/skeletons/ /usr/share/kinematics/skeletons/

USER 10001:10001
WORKDIR /tmp
EXPOSE 50051
ENV KIN_HEALTH_ADDR=127.0.0.1:50051
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD kinematics-cli --server="${KIN_HEALTH_ADDR}" --deadline_ms=2000 health > /dev/null || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/kinematics-server"]
CMD ["--listen=0.0.0.0:50051", "--plaintext"]
