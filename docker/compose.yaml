# Many machines' topology on one Docker host (issue 12): PostgreSQL, two stateless API servers
# and a scalable worker service. They share nothing but the database URL: uploads, results and
# previews live in PostgreSQL; each container's /data is only its local cache and scratch space.
#   docker compose -f docker/compose.yaml up --build --scale worker=4
# API servers on localhost:8080 and :8081 (put any HTTP load balancer in front). The one-machine
# deployment (SQLite, supervised workers) is docker/compose.single.yaml.
x-stippler: &stippler
  build:
    context: ..
    dockerfile: docker/Dockerfile
  restart: unless-stopped
  depends_on:
    db:
      condition: service_healthy
  environment:
    - STIPPLE_TOKEN=${STIPPLE_TOKEN:-}

services:
  db:
    image: postgres:15
    environment:
      - POSTGRES_USER=stipple
      - POSTGRES_PASSWORD=${STIPPLE_DB_PASSWORD:-stipple}
      - POSTGRES_DB=stipple
    volumes:
      - db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U stipple -d stipple"]
      interval: 2s
      timeout: 5s
      retries: 30

  # Applies the schema once before the servers start (they would also do it, under a lock).
  migrate:
    <<: *stippler
    restart: "no"
    command: ["--store", "postgresql://stipple:${STIPPLE_DB_PASSWORD:-stipple}@db/stipple",
              "--migrate-only"]

  api-1: &api
    <<: *stippler
    depends_on:
      migrate:
        condition: service_completed_successfully
    command: ["--store", "postgresql://stipple:${STIPPLE_DB_PASSWORD:-stipple}@db/stipple",
              "--workers", "0"]
    ports:
      - "8080:8080"
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && head -1 <&3 | grep -q ' 200 '"]
      interval: 5s
      timeout: 3s
      retries: 5

  api-2:
    <<: *api
    ports:
      - "8081:8080"

  # docker compose up --scale worker=N: every replica claims from the same queue.
  worker:
    <<: *stippler
    depends_on:
      migrate:
        condition: service_completed_successfully
    entrypoint: ["/build/worker/stipple-worker", "--data", "/data"]
    command: ["--store", "postgresql://stipple:${STIPPLE_DB_PASSWORD:-stipple}@db/stipple"]
    healthcheck:
      test: ["CMD", "bash", "-c", "kill -0 1"]  # the worker process is alive
      interval: 10s
      timeout: 3s
      retries: 3

volumes:
  db:
