# File: docker/compose.yaml
#
# The kinematics service with its healthcheck and its flags as configuration.
#   docker compose -f docker/compose.yaml up --build        (from the repository root)
#   build/bin/kinematics-cli --server=127.0.0.1:50051 health
# Scale out with `docker compose -f docker/compose.yaml up --scale kinematics=3` after removing
# the fixed host port (replicas are interchangeable: see docs/deploy.md).

name: kinematics

services:
  kinematics:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: kinematics:latest
    # Every server option as a flag (kinematics-server --help lists them all).
    command:
      - --listen=0.0.0.0:50051
      - --plaintext                   # on purpose: TLS ends in front (or use --tls_cert/--tls_key)
      - --threads=0                   # CPU worker threads; 0: the container's cores
      - --max_skeletons=1024          # LRU-bounded skeleton cache: entries ...
      - --max_cache_mb=256            # ... and approximate MiB
      - --max_dof=512
      - --max_batch=1048576
      - --max_message_mb=64
      - --max_ik_timeout_ms=10000
      - --default_ik_timeout_ms=50
      - --max_sessions=1024
      - --grace_period_ms=5000        # SIGTERM: time given to calls in flight
      - --preload_samples=true        # planar_2link, planar_3link, ur5, iiwa14
      - --skeleton=/usr/share/kinematics/skeletons/two_link.urdf,/usr/share/kinematics/skeletons/scara.json
      # With the shared robot models mounted (volume below): add them to --skeleton, e.g.
      # - --skeleton=/models/urdf/panda.urdf,/models/urdf/ur5.urdf
    environment:
      KIN_HEALTH_ADDR: 127.0.0.1:50051   # where the image's HEALTHCHECK asks grpc.health.v1
    ports:
      - "127.0.0.1:50051:50051"
    # volumes:
    #   - ../../shared/models:/models:ro
    init: true                         # PID 1 forwards SIGTERM; the server drains and exits 0
    stop_signal: SIGTERM
    stop_grace_period: 10s             # > --grace_period_ms
    read_only: true
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt: [no-new-privileges:true]
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "kinematics-cli", "--server=127.0.0.1:50051", "--deadline_ms=2000", "health"]
      interval: 10s
      timeout: 3s
      start_period: 5s
      retries: 3
    deploy:
      resources:
        limits:
          cpus: "2"
          memory: 512M
        reservations:
          cpus: "0.5"
          memory: 128M
