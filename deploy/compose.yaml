# filament scaled out on one Docker host: PostgreSQL, two API-only
# `filament serve --workers 0` and three `filament worker`, the database and
# the workers on a private network with no way out, the APIs also on a
# front network that publishes their ports on loopback.
#
#   export FILAMENT_TOKEN=$(openssl rand -hex 16) POSTGRES_PASSWORD=$(openssl rand -hex 16)
#   deploy/build-image.sh --bases      # only where no registry is reachable
#   docker-compose -f deploy/compose.yaml up -d --build
#   curl -s -H "Authorization: Bearer $FILAMENT_TOKEN" http://127.0.0.1:8081/v1/jobs
#
# API ports: FILAMENT_API1_PORT (8081) and FILAMENT_API2_PORT (8082); set one
# to the empty string for a port the engine chooses. Claims last
# FILAMENT_LEASE_SECONDS (5). The database keeps its files in the volume
# pgdata; `docker-compose -f deploy/compose.yaml down -v` removes it.

x-filament: &filament
  build:
    context: ..
  image: filament:latest
  environment:
    FILAMENT_STORE: postgres://filament@postgres:5432/filament
    PGPASSWORD: "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD, the database role's password}"
  depends_on:
    postgres:
      condition: service_healthy
  restart: unless-stopped
  stop_grace_period: 40s

x-api: &api
  <<: *filament
  command: ["serve", "--addr", "0.0.0.0:8080", "--workers", "0"]
  environment:
    FILAMENT_STORE: postgres://filament@postgres:5432/filament
    PGPASSWORD: "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD, the database role's password}"
    FILAMENT_TOKEN: "${FILAMENT_TOKEN:?set FILAMENT_TOKEN, the bearer token clients send}"
  networks: [private, front]
  # Readiness: 503 while the database cannot be reached (docs/operations.md).
  healthcheck:
    test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
    interval: 2s
    timeout: 3s
    retries: 3
    start_period: 10s

x-worker: &worker
  <<: *filament
  command: ["worker", "--workers", "1", "--lease-seconds", "${FILAMENT_LEASE_SECONDS:-5}"]
  networks: [private]
  # A worker serves no HTTP; it logs and retries while the store is away.
  healthcheck:
    disable: true
  cpus: 1.0

services:
  postgres:
    build: ./postgres
    image: filament-postgres:15
    environment:
      POSTGRES_USER: filament
      POSTGRES_DB: filament
      POSTGRES_PASSWORD: "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD, the database role's password}"
    volumes:
      - pgdata:/var/lib/postgresql/data
    networks: [private]
    healthcheck:
      test: ["CMD", "pg_isready", "-q", "-h", "127.0.0.1", "-U", "filament", "-d", "filament"]
      interval: 2s
      timeout: 3s
      retries: 5
      start_period: 20s
    restart: unless-stopped

  api-1:
    <<: *api
    ports: ["127.0.0.1:${FILAMENT_API1_PORT-8081}:8080"]
  api-2:
    <<: *api
    ports: ["127.0.0.1:${FILAMENT_API2_PORT-8082}:8080"]

  worker-1: *worker
  worker-2: *worker
  worker-3: *worker

networks:
  private:
    internal: true
  front: {}

volumes:
  pgdata: {}
