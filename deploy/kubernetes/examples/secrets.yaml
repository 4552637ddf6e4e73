# SPDX-License-Identifier: Apache-2.0
# The Secrets deploy/kubernetes/server.yaml mounts, with placeholders. Do not commit real keys:
# create them from files instead, e.g.
#   kubectl create secret tls gkplan-server-tls --cert=server.crt --key=server.key
#   kubectl create secret generic gkplan-server-tokens --from-file=tokens.txt
apiVersion: v1
kind: Secret
metadata:
  name: gkplan-server-tls
type: kubernetes.io/tls
stringData:
  # CHANGE: the server certificate chain (PEM); its names must be the ones
  # robots dial (the Service's DNS name, the ingress host).
  tls.crt: |
    -----BEGIN CERTIFICATE-----
    REPLACE
    -----END CERTIFICATE-----
  tls.key: |
    -----BEGIN PRIVATE KEY-----
    REPLACE
    -----END PRIVATE KEY-----
---
apiVersion: v1
kind: Secret
metadata:
  name: gkplan-server-tokens
type: Opaque
stringData:
  # CHANGE: one token a line, `ROBOT-NAME TOKEN` or `TOKEN` (docs/server.md).
  tokens.txt: |
    robot-1 REPLACE-WITH-A-LONG-RANDOM-TOKEN
