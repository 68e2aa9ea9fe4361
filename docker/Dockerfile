# The platform image: the tiangou package, its CLI and its dependencies (CPU torch), installed through the
# committed lock (requirements.lock, a pip constraints file) so the image runs the versions the suite passed with.
FROM python:3.11-slim
RUN apt-get update && apt-get install -y --no-install-recommends build-essential git && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/tiangou
ARG TORCH_VERSION=2.13.0
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu
COPY requirements.lock pyproject.toml README.md ./
RUN pip install --no-cache-dir -c requirements.lock pip setuptools
# torch first, from TORCH_INDEX as an extra index (its +cpu build wins over PyPI's CUDA one; its own
# dependencies stay on the lock's pins), so the project's range is already met
RUN pip install --no-cache-dir -c requirements.lock --extra-index-url ${TORCH_INDEX} torch==${TORCH_VERSION}
# the dependencies before the sources, so editing the code does not reinstall (or recompile) them
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/deps.txt \
    && pip install --no-cache-dir -c requirements.lock -r /tmp/deps.txt && rm /tmp/deps.txt
COPY tiangou ./tiangou
COPY tasks ./tasks
COPY flows ./flows
COPY conf ./conf
COPY data ./data
COPY prefect.yaml ./
RUN pip install --no-cache-dir -c requirements.lock --no-build-isolation --no-deps -e .
# TIANGOU_PROJECT: where prefect.yaml's pull step finds the code (set_working_directory)
ENV TIANGOU_HOME=/state TIANGOU_PROJECT=/opt/tiangou
ENTRYPOINT ["tiangou"]
CMD ["--help"]
