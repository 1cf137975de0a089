#!/usr/bin/env bash
# Run the sweep of sweep-job.yaml as a Kubernetes Indexed Job, then tabulate the shared folder.
#
#   scripts/cluster/kubernetes/submit.sh [NAMESPACE]
#
# Needs the image pgrad:latest (see Dockerfile) where the cluster can pull it, and the
# ReadWriteMany claim of results-pvc.yaml. The table lands in the claim at sweep/table.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ns=(--namespace "${1:-default}")
kubectl "${ns[@]}" apply -f "$here/results-pvc.yaml"
kubectl "${ns[@]}" apply -f "$here/sweep-job.yaml"
kubectl "${ns[@]}" wait --for=condition=complete --timeout=24h job/pgrad-sweep
kubectl "${ns[@]}" apply -f "$here/table-job.yaml"
kubectl "${ns[@]}" wait --for=condition=complete --timeout=1h job/pgrad-table
kubectl "${ns[@]}" logs job/pgrad-table
