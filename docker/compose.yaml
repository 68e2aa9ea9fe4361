# The platform as services, the same topology as `tiangou services up`: Postgres (databases mlflow and prefect),
# an MLflow server (Postgres backend, artifact volume, one worker), a Prefect server (Postgres) and one process
# worker on pool `local`, a Dask scheduler with two single-threaded workers, and the platform CLI.
#   docker compose -f docker/compose.yaml up -d --wait
#   docker compose -f docker/compose.yaml run --rm --entrypoint prefect tiangou --no-prompt deploy --all  # prefect.yaml
#   docker compose -f docker/compose.yaml run --rm tiangou run transfer --preset quick
# UIs: MLflow http://127.0.0.1:5000, Prefect http://127.0.0.1:4200, Dask http://127.0.0.1:8787 (loopback only).
name: tiangou

# One image for every platform service: only mlflow has `build:`; compose builds it once and the others reuse
# it (compose never pulls an image that another service of the project builds).
x-platform: &platform
  image: tiangou:local

x-platform-env: &platform-env
  MLFLOW_TRACKING_URI: http://mlflow:5000
  PREFECT_API_URL: http://prefect-server:4200/api
  TIANGOU_HOME: /state
  PREFECT_LOCAL_STORAGE_PATH: /state/prefect/storage

# Where flows run (the CLI, the Prefect worker): the default --dask-address of the CLI.
x-flow-env: &flow-env
  <<: *platform-env
  TIANGOU_DASK_ADDRESS: tcp://dask-scheduler:8786

# The images have python, not necessarily curl: health probes are python one-liners.
x-health: &health
  interval: 5s
  timeout: 5s
  retries: 30
  start_period: 20s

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
      # over TCP: during first-start init the server listens on its socket only, before init.sql has run
      test: ["CMD-SHELL", "pg_isready -h 127.0.0.1 -U tiangou"]
      interval: 5s
      timeout: 5s
      retries: 20

  mlflow:
    <<: *platform
    build: {context: .., dockerfile: docker/Dockerfile}
    entrypoint: ["mlflow"]
    # --allowed-hosts: MLflow checks the Host header; the other containers address it as mlflow:5000
    command: ["server", "--host", "0.0.0.0", "--port", "5000", "--workers", "1",
              "--backend-store-uri", "postgresql://tiangou:tiangou@postgres:5432/mlflow",
              "--artifacts-destination", "/mlartifacts",
              "--allowed-hosts", "mlflow,mlflow:5000,localhost:5000,127.0.0.1:5000"]
    environment:
      MLFLOW_SERVER_ENABLE_JOB_EXECUTION: "false"
    volumes:
      - mlartifacts:/mlartifacts
    ports: ["127.0.0.1:5000:5000"]
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:5000/health', timeout=4)"]
    depends_on:
      postgres: {condition: service_healthy}

  prefect-server:
    <<: *platform  # the lock's Prefect, the version the worker and the flows run
    entrypoint: ["prefect"]
    command: ["server", "start", "--host", "0.0.0.0", "--port", "4200"]
    environment:
      PREFECT_API_DATABASE_CONNECTION_URL: postgresql+asyncpg://tiangou:tiangou@postgres:5432/prefect
      PREFECT_SERVER_ANALYTICS_ENABLED: "false"
    ports: ["127.0.0.1:4200:4200"]
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:4200/api/health', timeout=4)"]
    depends_on:
      postgres: {condition: service_healthy}

  prefect-worker:
    <<: *platform
    entrypoint: ["prefect"]
    command: ["worker", "start", "--pool", "local", "--type", "process"]
    environment: *flow-env
    volumes:
      - state:/state
    depends_on:
      prefect-server: {condition: service_healthy}
      mlflow: {condition: service_healthy}
      dask-scheduler: {condition: service_healthy}

  dask-scheduler:
    <<: *platform
    entrypoint: ["dask"]
    command: ["scheduler", "--host", "0.0.0.0", "--port", "8786", "--dashboard-address", ":8787"]
    ports: ["127.0.0.1:8786:8786", "127.0.0.1:8787:8787"]
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 8786), 4).close()"]

  # two single-threaded workers in total: one container, --nworkers 2 (no replicas)
  dask-worker:
    <<: *platform
    entrypoint: ["dask"]
    command: ["worker", "tcp://dask-scheduler:8786", "--nthreads", "1", "--nworkers", "2"]
    environment: *platform-env
    volumes:
      - state:/state
    depends_on:
      dask-scheduler: {condition: service_healthy}
      mlflow: {condition: service_healthy}
      prefect-server: {condition: service_healthy}

  tiangou:
    <<: *platform
    environment: *flow-env
    volumes:
      - state:/state
    depends_on:
      mlflow: {condition: service_healthy}
      prefect-server: {condition: service_healthy}
      dask-scheduler: {condition: service_healthy}
    profiles: [cli]

volumes:
  pgdata: {}
  mlartifacts: {}
  state: {}
