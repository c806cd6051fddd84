# syntax=docker/dockerfile:1
# mitl-planner: the HTTP service (default command) or a job worker (`python -m app worker`).

# ---- build: a virtual environment with the project and its dependencies
# The dependencies come from the lock (requirements/runtime.txt: every version pinned, every
# file checked against its hash; the distributed extra and the build backend included), then
# the project itself with no resolution of its own (--no-deps).
FROM python:3.11-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
RUN python -m venv /opt/venv
COPY requirements/runtime.txt ./requirements/runtime.txt
RUN /opt/venv/bin/pip install --require-hashes -r requirements/runtime.txt
COPY pyproject.toml README.md ./
COPY grammar ./grammar
COPY planner ./planner
COPY sim ./sim
COPY app ./app
RUN /opt/venv/bin/pip install --no-deps --no-build-isolation .

# ---- runtime: slim, non-root
# The server listens on ALL interfaces of the container (MITL_HOST=0.0.0.0), and with no
# key: anyone who reaches the published port can use every /v1 route. Set one with
#   docker run -e MITL_API_KEY="$(openssl rand -hex 32)" -p 127.0.0.1:8000:8000 ...
# (clients send "Authorization: Bearer <key>" or "X-API-Key: <key>"; /healthz, /readyz and
# /metrics stay open), or publish the port on a trusted interface only. Limits (header and
# body timeouts, connection and event-stream caps) are MITL_* settings: docs/operations.md.
# Behind a reverse proxy, set MITL_TRUSTED_PROXIES to its address so that X-Forwarded-For
# names the client (uvicorn's own proxy headers stay off: --no-proxy-headers).
# The compiled caches (the simulation core and the MuJoCo law, numba; the grammar's LALR
# tables, lark) live in /var/cache/mitl/mitl-planner, built at build time (below) by the
# user the container runs as. NUMBA_CPU_NAME=generic: machine code for any CPU of the
# architecture, so the cache built on the build machine serves every machine the image runs
# on (numba keys its cache by CPU model: built for the build machine's own, it would be
# compiled again at the first start on any other). Measured cost: none above the noise of a
# shared machine, about 15 % (docs/operations.md, "The first start").
FROM python:3.11-slim AS runtime
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    MPLBACKEND=Agg \
    MITL_HOST=0.0.0.0 \
    MITL_PORT=8000 \
    MITL_DATA_DIR=/data \
    XDG_CACHE_HOME=/var/cache/mitl \
    MITL_SIM_CACHE_DIR=/var/cache/mitl/mitl-planner \
    NUMBA_CACHE_DIR=/var/cache/mitl/mitl-planner \
    NUMBA_CPU_NAME=generic
# libegl1 + libegl-mesa0: offscreen rendering of the robots' pictures (settings.plant
# "mujoco"; without them a job still runs and warns that it has no pictures). Unpinned: the
# base image's Debian release fixes their versions.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libegl1 libegl-mesa0 \
    && rm -rf /var/lib/apt/lists/*
RUN groupadd --system --gid 10001 mitl \
    && useradd --system --uid 10001 --gid mitl --home-dir /data mitl \
    && mkdir -p /data /var/cache/mitl && chown 10001:10001 /data /var/cache/mitl
COPY --from=build /opt/venv /opt/venv
WORKDIR /data
USER 10001:10001
# Every compiled cache, built now as uid 10001 into the directories above: a container's first
# start and first job compile nothing (exits non-zero, failing the build, if one cannot be built).
RUN python -m app warm
EXPOSE 8000
VOLUME ["/data"]
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status != 200)"]
CMD ["uvicorn", "app.main:app", "--host", "0.0.0.0", "--port", "8000", "--http", "app.server:GuardedH11Protocol", "--timeout-keep-alive", "5", "--no-proxy-headers"]
