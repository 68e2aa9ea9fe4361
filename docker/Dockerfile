# The platform image: the tiangou package, its CLI and its dependencies (CPU torch).
FROM python:3.11-slim
RUN apt-get update && apt-get install -y --no-install-recommends build-essential git && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/tiangou
# torch first, pinned to the CPU build, so the project's range is already satisfied
RUN pip install --no-cache-dir torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
COPY pyproject.toml README.md ./
COPY tiangou ./tiangou
COPY tasks ./tasks
COPY flows ./flows
COPY conf ./conf
COPY data ./data
COPY prefect.yaml ./
RUN pip install --no-cache-dir -e . psycopg2-binary
ENV TIANGOU_HOME=/state TIANGOU_PROJECT=/opt/tiangou
ENTRYPOINT ["tiangou"]
CMD ["--help"]
