# File: docker/k8s/service.yaml
#
# kinematics-headless: a headless Service (no cluster IP): its DNS name resolves to the IP of
# every ready pod, so a gRPC client with the round_robin policy opens one connection per pod and
# spreads calls over all of them:
#   target  dns:///kinematics-headless.<namespace>.svc.cluster.local:50051
#   service config  {"loadBalancingConfig": [{"round_robin": {}}]}
# kinematics: a regular ClusterIP Service for clients without client-side load balancing or for
# an L7 proxy (Envoy, a gRPC-aware ingress or mesh) that balances per call. Through a plain
# ClusterIP, kube-proxy balances per TCP connection: one long-lived gRPC channel then sticks to
# one pod.
apiVersion: v1
kind: Service
metadata:
  name: kinematics-headless
  labels:
    app.kubernetes.io/name: kinematics
spec:
  clusterIP: None
  # Only ready pods are published (the default); a pod leaves DNS when its readiness probe fails.
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: kinematics
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
---
apiVersion: v1
kind: Service
metadata:
  name: kinematics
  labels:
    app.kubernetes.io/name: kinematics
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: kinematics
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
