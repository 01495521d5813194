# File: docker/k8s/deployment.yaml
#
# Three interchangeable replicas of the kinematics service. Probes use Kubernetes' native gRPC
# probe (GA since 1.27) against the standard grpc.health.v1 service of the server (SERVING once
# the preloaded skeletons are compiled; NOT_SERVING as soon as SIGTERM arrives).
#   kubectl apply -f docker/k8s/
# The image: build docker/Dockerfile and push it where the cluster pulls from, then set
# `image:` below (or `kubectl set image deployment/kinematics server=REGISTRY/kinematics:TAG`).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: kinematics
  labels:
    app.kubernetes.io/name: kinematics
    app.kubernetes.io/component: server
spec:
  replicas: 3
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: kinematics
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: kinematics
        app.kubernetes.io/component: server
      annotations:
        # For a Prometheus using the common pod-annotation scrape config.
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # > --grace_period_ms (5 s) + the preStop delay (3 s).
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: kinematics
      containers:
        - name: server
          image: kinematics:latest
          imagePullPolicy: IfNotPresent
          args:
            - --listen=0.0.0.0:50051
            - --plaintext                  # in-cluster; TLS at the mesh/ingress (or --tls_cert/--tls_key)
            - --http_listen=0.0.0.0:8080   # /metrics, /healthz, POST /v1/<Method> (docs/operations.md)
            - --log_format=json            # one JSON object per line, an access line per call
            - --threads=2                  # = the CPU limit below
            - --max_skeletons=1024
            - --max_cache_mb=256           # well under the memory limit
            - --max_sessions=1024
            - --grace_period_ms=5000
            - --preload_samples=true
            - --skeleton=/usr/share/kinematics/skeletons/two_link.urdf,/usr/share/kinematics/skeletons/scara.json
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: http
              containerPort: 8080
              protocol: TCP
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:
              # Give the endpoints controller and the clients' resolvers time to drop this pod
              # before SIGTERM makes the server refuse new calls.
              exec:
                command: ["sleep", "3"]
          resources:
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: tmp
          emptyDir:
            medium: Memory
            sizeLimit: 16Mi
---
# Keep at least two replicas through voluntary disruptions (node drains, upgrades).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: kinematics
spec:
  minAvailable: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: kinematics
