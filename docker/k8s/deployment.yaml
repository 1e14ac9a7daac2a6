# The HTTP API: stateless replicas for single frames (batches run where they were posted; use
# the Indexed Job below for large batches). Resource requests match the llvmpipe thread count:
# 2 CPUs -> 1 worker x LP_NUM_THREADS=2 (docker/entrypoint.sh).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: terrell
  labels: {app: terrell}
spec:
  replicas: 2
  selector:
    matchLabels: {app: terrell}
  template:
    metadata:
      labels: {app: terrell}
    spec:
      terminationGracePeriodSeconds: 70
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: terrell
          image: registry.example.com/terrell:0.1.0
          args: ["serve"]
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: TERRELL_WORKERS, value: "1"}
            - {name: LP_NUM_THREADS, value: "2"}
            - {name: TERRELL_TIMEOUT_MS, value: "60000"}
            # Within terminationGracePeriodSeconds: renders past it are abandoned (503).
            - {name: TERRELL_DRAIN_TIMEOUT_MS, value: "60000"}
            # Requests reach the pods from the ingress controller's few addresses: the
            # per-client cap is the Ingress's (limit-connections below), not the service's.
            - {name: TERRELL_MAX_REQUESTS_PER_CLIENT, value: "0"}
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 4Gi}
          readinessProbe:
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            initialDelaySeconds: 10
            periodSeconds: 15
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: terrell
spec:
  selector: {app: terrell}
  ports:
    - {name: http, port: 80, targetPort: http}
---
# The way in (ingress-nginx). It reads each request whole before a pod sees it; the annotations
# cap connections per client address and body size. Header and body timeouts are the
# controller's ConfigMap keys (client-header-timeout: "5", client-body-timeout: "30").
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: terrell
  annotations:
    nginx.ingress.kubernetes.io/limit-connections: "32"
    nginx.ingress.kubernetes.io/proxy-body-size: 64m
    nginx.ingress.kubernetes.io/proxy-read-timeout: "70"
spec:
  ingressClassName: nginx
  rules:
    - http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service: {name: terrell, port: {name: http}}
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: terrell
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: terrell}
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
