# SPDX-License-Identifier: Apache-2.0
# File: docker/prometheus/prometheus.yml
#
# Prometheus scraping the kinematics-server replicas' HTTP port (--http_listen): GET /metrics.
# Placeholders, a dollar sign and the name in braces below (scripts/ops-test.sh substitutes them):
#   KIN_SCRAPE_INTERVAL  e.g. 15s in production, 1s in the test
#   KIN_SCRAPE_TARGETS   the replicas' HTTP host:port, a YAML flow list: ["kin-1:8080", ...]
# In Kubernetes, replace static_configs by kubernetes_sd_configs (role: pod) selecting the pods.
global:
  scrape_interval: ${KIN_SCRAPE_INTERVAL}
  evaluation_interval: ${KIN_SCRAPE_INTERVAL}

scrape_configs:
  - job_name: kinematics
    metrics_path: /metrics
    scrape_timeout: 1s
    static_configs:
      - targets: ${KIN_SCRAPE_TARGETS}
