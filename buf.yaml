# buf.yaml — lint and breaking-change rules for proto/ (scripts/buf-check.sh runs
# `buf lint` and `buf breaking` in CI with the @bufbuild/buf npm package of tools/buf/).
version: v2
modules:
  - path: proto
lint:
  use:
    - STANDARD
  except:
    # The service is kinematics.v1.Kinematics, not KinematicsService: the name is part of every
    # method's path on the wire (/kinematics.v1.Kinematics/SolveIk), in clients' service
    # configs and in the health checks that name it. Renaming it would break every client.
    - SERVICE_SUFFIX
  ignore:
    # A copy of gRPC's standard health protocol: its names (Health, Check/Watch sharing
    # HealthCheckRequest, UNKNOWN = 0) are fixed by that specification and by every
    # health-checking client; they are not ours to change.
    - proto/grpc/health/v1/health.proto
breaking:
  use:
    # Wire and generated-source compatibility (FILE: no field, enum value, message, RPC removed,
    # renamed or renumbered; no type change) against releases/proto/LATEST (see README, Versions).
    - FILE
