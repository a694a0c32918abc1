# biped-teleop in a container: for now the headless walk (`biped-teleop run`); the browser
# app will publish its port here when it exists.
FROM python:3.11-slim

# OSMesa lets MuJoCo render offscreen (scenario snapshots); the base image fixes its version.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libosmesa6 \
    && rm -rf /var/lib/apt/lists/*

ENV MUJOCO_GL=osmesa PYTHONDONTWRITEBYTECODE=1 PIP_NO_CACHE_DIR=1
WORKDIR /opt/biped-teleop
COPY pyproject.toml README.md ./
COPY app ./app
COPY controller ./controller
COPY assets ./assets
COPY recordings ./recordings
# Editable: the robot file and the tracks are read from this folder.
RUN pip install --no-cache-dir -e . \
    && useradd --uid 10001 --create-home teleop \
    && chown -R 10001 /opt/biped-teleop/recordings
USER 10001
ENTRYPOINT ["biped-teleop"]
CMD ["run"]
