# SPDX-License-Identifier: Apache-2.0
# meshadapt on Kubernetes: `kubectl apply -k deploy/k8s` (validated offline by tests/deploy/k8s_validate.sh).
# Clients balance across the pods themselves, over the headless Service:
#   dns:///meshadapt.meshadapt.svc.cluster.local:50051  with the round_robin policy.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: meshadapt
resources:
  - namespace.yaml
  - serviceaccount.yaml
  - networkpolicy.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
# The ConfigMap meshadapt-flags: server flags as MESHADAPT_<FLAG> (docs/service.md, "Flags"), read by the
# pods with envFrom. Its generated name carries a hash of the contents, so editing a value here and
# re-applying rolls the pods. Sizing (deployment.yaml): 2 workers per pod (= the CPU request), 2 more requests
# admitted while they upload or wait, and an admission budget that fits the memory limit.
configMapGenerator:
  - name: meshadapt-flags
    literals:
      - MESHADAPT_LISTEN=0.0.0.0:50051
      - MESHADAPT_METRICS_LISTEN=0.0.0.0:9464
      - MESHADAPT_LOG_FORMAT=json
      - MESHADAPT_WORKERS=2
      - MESHADAPT_QUEUE=2
      - MESHADAPT_MAX_CELLS=4000000
      - MESHADAPT_MAX_MEMORY=1536MiB
      - MESHADAPT_GRACE_PERIOD=45
      # Connections get GOAWAY after 5 min (+-10%), so long-lived clients re-resolve the headless Service and
      # spread onto pods the HPA added; calls open then keep the old connection up to 60 s more (over the
      # drain's 45 s: no call is cut here that a drain would have let finish).
      - MESHADAPT_MAX_CONNECTION_AGE=300
      - MESHADAPT_MAX_CONNECTION_AGE_GRACE=60
images:
  - name: meshadapt
    newTag: 0.1.0
