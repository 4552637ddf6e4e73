# SPDX-License-Identifier: Apache-2.0
# gkplan-server on Kubernetes: 3 stateless replicas with probes on the
# plaintext health port, TLS and bearer tokens from Secrets (examples/secrets.yaml),
# a PodDisruptionBudget, a Service (kube-proxy balances connections) and a
# headless Service (clients balance calls: PlannerClient with round_robin on
# dns:///gkplan-server-headless.NAMESPACE.svc.cluster.local:50051).
#   kubectl create secret ...   (examples/secrets.yaml shows both)
#   kubectl apply -f deploy/kubernetes/server.yaml
# docs/deployment.md. tests/deploy/manifests_test.py checks what must hold.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: gkplan-server
  labels:
    app.kubernetes.io/name: gkplan-server
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: gkplan-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gkplan-server
    spec:
      # SIGTERM: health turns NOT_SERVING, the readiness probe fails and the
      # endpoints drop the pod during --shutdown-delay-ms (5 s), then
      # in-flight calls drain for up to --drain-ms (20 s). Longer than both.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: gkplan-server
          image: gkplan:latest
          imagePullPolicy: IfNotPresent
          args:
            - --listen=0.0.0.0:50051
            - --health-listen=0.0.0.0:50052
            - --workers=2
            - --max-queue=64
            - --shutdown-delay-ms=5000
            - --drain-ms=20000
            - --tls-cert=/etc/gkplan/tls/tls.crt
            - --tls-key=/etc/gkplan/tls/tls.key
            - --tokens=/etc/gkplan/tokens/tokens.txt
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: health
              containerPort: 50052
              protocol: TCP
          # Kubernetes' own gRPC probe (1.24+): plaintext, no token, hence
          # the separate health port.
          startupProbe:
            grpc:
              port: 50052
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50052
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50052
            periodSeconds: 10
            failureThreshold: 3
          # --workers=2 planning threads, each busy at 100 % of a core while
          # it plans; a planner's workspace is tens of MiB at most.
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tls
              mountPath: /etc/gkplan/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/gkplan/tokens
              readOnly: true
      volumes:
        - name: tls
          secret:
            secretName: gkplan-server-tls
        - name: tokens
          secret:
            secretName: gkplan-server-tokens
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: gkplan-server
spec:
  minAvailable: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: gkplan-server
---
# One virtual IP; kube-proxy balances TCP connections, so a client with one
# long-lived HTTP/2 connection talks to one replica. Fine for many robots.
apiVersion: v1
kind: Service
metadata:
  name: gkplan-server
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: gkplan-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
---
# Headless: DNS answers with every ready pod's address, and a gRPC client with
# the round_robin policy spreads its calls over all of them.
apiVersion: v1
kind: Service
metadata:
  name: gkplan-server-headless
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: gkplan-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
