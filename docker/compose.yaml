# Terrell on one machine.
#   docker compose -f docker/compose.yaml up --build                 one service on :8080
#   docker compose -f docker/compose.yaml --profile replicated up --build --scale terrell=4
#                                                                   4 replicas behind nginx on :8090
name: terrell
services:
  terrell:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: terrell:latest
    init: true
    ports:
      - "127.0.0.1:8080-8089:8080"
    environment:
      # Unset, the entrypoint sizes workers and llvmpipe threads to the CPU quota.
      TERRELL_TIMEOUT_MS: "60000"
      # Renders still running this long after SIGTERM are abandoned (under stop_grace_period).
      TERRELL_DRAIN_TIMEOUT_MS: "60000"
    volumes:
      - terrell-data:/data
    deploy:
      resources:
        limits:
          cpus: "2"
    healthcheck:
      test: ["CMD", "/usr/local/bin/terrell", "healthcheck"]
      interval: 15s
      timeout: 5s
      start_period: 20s
      retries: 3
    stop_grace_period: 70s

  lb:
    profiles: ["replicated"]
    build:
      context: ..
      dockerfile: docker/nginx/Dockerfile
    ports:
      - "127.0.0.1:8090:8080"
    depends_on:
      terrell:
        condition: service_healthy

volumes:
  terrell-data:
