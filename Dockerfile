# The Planning Workbench server in a container: the REST API on port 8000, data in /data.
#   docker build -t planning-workbench .
#   docker run -p 8000:8000 -v workbench-data:/data -e WORKBENCH_TOKEN=<16+ characters> planning-workbench
# BASE may name a locally built image with the same Python (e.g. for podman without a registry).
ARG BASE=python:3.11-slim-bookworm
FROM ${BASE}

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    WORKBENCH_DATA_DIR=/data \
    WORKBENCH_CACHE=/data/cache \
    NUMBA_CACHE_DIR=/opt/numba-cache \
    PATH=/opt/venv/bin:$PATH

RUN groupadd --system --gid 10001 workbench \
    && useradd --system --uid 10001 --gid workbench --home-dir /app --shell /usr/sbin/nologin workbench \
    && mkdir -p /data \
    && chown workbench:workbench /data

WORKDIR /app
# the README's install: a virtual environment and an editable install of this checkout (the
# package finds its robots, scenes and static files next to itself)
COPY pyproject.toml README.md ./
COPY workbench ./workbench
COPY robots ./robots
COPY scenes ./scenes
COPY static ./static
# the compiled kernels are prepared here, once (about half a CPU-minute): a container starts
# warm, every run loads them from the image
RUN python3 -m venv /opt/venv \
    && pip install --no-cache-dir -e . \
    && workbench prepare \
    && chown -R workbench:workbench /opt/numba-cache

USER 10001:10001
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4).status != 200)"]
# off loopback the server refuses to start without WORKBENCH_TOKEN; clients reach it under
# names this image cannot know, so any Host is allowed (the token still guards every route)
CMD ["workbench", "serve", "--host", "0.0.0.0", "--port", "8000", "--allow-host", "*", "--no-gui"]
