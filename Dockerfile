# syntax=docker/dockerfile:1
# mitl-planner: the HTTP service (default command) or a job worker (`python -m app worker`).

# ---- build: a virtual environment with the project and its dependencies
FROM python:3.11-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
RUN python -m venv /opt/venv
COPY pyproject.toml README.md ./
COPY grammar ./grammar
COPY planner ./planner
COPY sim ./sim
COPY app ./app
RUN /opt/venv/bin/pip install ".[distributed]" \
    && /opt/venv/bin/python -c "import grammar; grammar.parse('p')"  # caches the LALR tables

# ---- runtime: slim, non-root
# The server listens on ALL interfaces of the container (MITL_HOST=0.0.0.0), and with no
# key: anyone who reaches the published port can use every /v1 route. Set one with
#   docker run -e MITL_API_KEY="$(openssl rand -hex 32)" -p 127.0.0.1:8000:8000 ...
# (clients send "Authorization: Bearer <key>" or "X-API-Key: <key>"; /healthz, /readyz and
# /metrics stay open), or publish the port on a trusted interface only. Limits (header and
# body timeouts, connection and event-stream caps) are MITL_* settings: docs/operations.md.
# Behind a reverse proxy, set MITL_TRUSTED_PROXIES to its address so that X-Forwarded-For
# names the client (uvicorn's own proxy headers stay off: --no-proxy-headers).
FROM python:3.11-slim AS runtime
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    MPLBACKEND=Agg \
    MITL_HOST=0.0.0.0 \
    MITL_PORT=8000 \
    MITL_DATA_DIR=/data
# libegl1 + libegl-mesa0: offscreen rendering of the robots' pictures (settings.plant
# "mujoco"; without them a job still runs and warns that it has no pictures). Unpinned: the
# base image's Debian release fixes their versions.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libegl1 libegl-mesa0 \
    && rm -rf /var/lib/apt/lists/*
RUN groupadd --system --gid 10001 mitl \
    && useradd --system --uid 10001 --gid mitl --home-dir /data mitl \
    && mkdir -p /data && chown 10001:10001 /data
COPY --from=build /opt/venv /opt/venv
WORKDIR /data
USER 10001:10001
EXPOSE 8000
VOLUME ["/data"]
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status != 200)"]
CMD ["uvicorn", "app.main:app", "--host", "0.0.0.0", "--port", "8000", "--http", "app.server:GuardedH11Protocol", "--timeout-keep-alive", "5", "--no-proxy-headers"]
