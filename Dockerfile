# biped-teleop in a container: the browser app on port 8080 and the Zenoh device port 7447.
#   docker build -t biped-teleop .
#   docker run --rm -p 127.0.0.1:8080:8080 -p 127.0.0.1:7447:7447 biped-teleop
# Inside, serve listens on every interface of the container; publish the ports on the host's
# loopback as above unless other machines should reach them (Zenoh then needs authentication:
# docs/zenoh.md). The page's URL, with its token, is in the container's log
# (`-e BIPED_TELEOP_TOKEN=...` fixes the token).
# The image installs exactly the pins of uv.lock (no test extra), as `make run` does.
FROM python:3.11.11-slim-bookworm AS build
WORKDIR /src
ENV UV_PROJECT_ENVIRONMENT=/opt/venv UV_PYTHON_DOWNLOADS=never UV_COMPILE_BYTECODE=1 UV_LINK_MODE=copy
COPY scripts/uv-bootstrap.txt scripts/
RUN pip install --no-cache-dir --require-hashes --no-deps -r scripts/uv-bootstrap.txt
COPY pyproject.toml uv.lock README.md ./
RUN uv sync --frozen --no-install-project --no-dev --python /usr/local/bin/python3.11
COPY app ./app
COPY controller ./controller
COPY assets ./assets
COPY recordings ./recordings
RUN uv sync --frozen --no-dev --no-editable --python /usr/local/bin/python3.11

FROM python:3.11.11-slim-bookworm
# OSMesa lets MuJoCo render offscreen (the scenario snapshots); the base image fixes its version.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libosmesa6 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --uid 10001 --create-home teleop
COPY --from=build /opt/venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH MUJOCO_GL=osmesa PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1
USER 10001
WORKDIR /home/teleop
EXPOSE 8080 7447
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s \
    CMD ["python", "-c", "import http.client as h; c = h.HTTPConnection('127.0.0.1', 8080, timeout=4); c.request('GET', '/'); c.getresponse()"]
ENTRYPOINT ["biped-teleop"]
CMD ["serve", "--host", "0.0.0.0", "--port", "8080", "--zenoh-listen", "tcp/0.0.0.0:7447", "--zenoh-insecure"]
