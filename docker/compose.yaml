# The platform as services: Postgres, an MLflow server (Postgres backend, artifact volume), a Prefect
# server and worker, a Dask scheduler and workers, and the platform image that runs the flows.
#   docker compose -f docker/compose.yaml up -d postgres mlflow prefect-server dask-scheduler dask-worker prefect-worker
#   docker compose -f docker/compose.yaml run --rm tiangou run transfer --preset quick
# UIs: MLflow http://127.0.0.1:5000, Prefect http://127.0.0.1:4200, Dask http://127.0.0.1:8787 (bound to loopback).
name: tiangou

x-platform-env: &platform-env
  MLFLOW_TRACKING_URI: http://mlflow:5000
  PREFECT_API_URL: http://prefect-server:4200/api
  TIANGOU_HOME: /state
  PREFECT_LOCAL_STORAGE_PATH: /state/prefect/storage

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: tiangou
      POSTGRES_PASSWORD: tiangou
      POSTGRES_DB: mlflow
    volumes:
      - pgdata:/var/lib/postgresql/data
      - ./postgres-init.sql:/docker-entrypoint-initdb.d/init.sql:ro
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U tiangou"]
      interval: 5s
      retries: 20

  mlflow:
    build: {context: .., dockerfile: docker/Dockerfile}
    entrypoint: ["mlflow"]
    command: ["server", "--host", "0.0.0.0", "--port", "5000", "--workers", "1",
              "--backend-store-uri", "postgresql://tiangou:tiangou@postgres:5432/mlflow",
              "--artifacts-destination", "/mlartifacts"]
    environment:
      MLFLOW_SERVER_ENABLE_JOB_EXECUTION: "false"
    volumes:
      - mlartifacts:/mlartifacts
    ports: ["127.0.0.1:5000:5000"]
    depends_on:
      postgres: {condition: service_healthy}

  prefect-server:
    image: prefecthq/prefect:3.9.4-python3.11
    command: ["prefect", "server", "start", "--host", "0.0.0.0", "--port", "4200"]
    environment:
      PREFECT_API_DATABASE_CONNECTION_URL: postgresql+asyncpg://tiangou:tiangou@postgres:5432/prefect
      PREFECT_SERVER_ANALYTICS_ENABLED: "false"
    ports: ["127.0.0.1:4200:4200"]
    depends_on:
      postgres: {condition: service_healthy}

  prefect-worker:
    build: {context: .., dockerfile: docker/Dockerfile}
    entrypoint: ["prefect"]
    command: ["worker", "start", "--pool", "local", "--type", "process"]
    environment: *platform-env
    volumes:
      - state:/state
    depends_on: [prefect-server, mlflow]

  dask-scheduler:
    build: {context: .., dockerfile: docker/Dockerfile}
    entrypoint: ["dask"]
    command: ["scheduler", "--host", "0.0.0.0", "--port", "8786", "--dashboard-address", ":8787"]
    ports: ["127.0.0.1:8786:8786", "127.0.0.1:8787:8787"]

  dask-worker:
    build: {context: .., dockerfile: docker/Dockerfile}
    entrypoint: ["dask"]
    command: ["worker", "tcp://dask-scheduler:8786", "--nthreads", "1", "--nworkers", "2"]
    environment: *platform-env
    volumes:
      - state:/state
    depends_on: [dask-scheduler, mlflow, prefect-server]
    deploy:
      replicas: 2

  tiangou:
    build: {context: .., dockerfile: docker/Dockerfile}
    environment:
      <<: *platform-env
      TIANGOU_DASK_ADDRESS: tcp://dask-scheduler:8786
    volumes:
      - state:/state
    depends_on: [mlflow, prefect-server, dask-scheduler]
    profiles: [cli]

volumes:
  pgdata: {}
  mlartifacts: {}
  state: {}
