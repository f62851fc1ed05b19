# pudrive, headless: the study in a container, runs written to the mounted /runs volume.
#   docker build -f docker/Dockerfile -t pudrive .
#   docker run --rm -v "$PWD/runs:/runs" pudrive study configs/smoke.yaml --set output=/runs/smoke
FROM python:3.11-slim-bookworm

# PyTorch's CPU wheels; build with --build-arg TORCH_INDEX_URL= to use the default index.
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu

# The SUMO wheels link X11 and GL libraries even headless: without these, import libsumo fails.
# Not version-pinned: bookworm's security updates should reach the image.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libx11-6 libxext6 libxrender1 libgl1 libatomic1 \
    && rm -rf /var/lib/apt/lists/*

RUN useradd --create-home --uid 1000 pudrive \
    && mkdir -p /opt/pudrive /runs && chown pudrive:pudrive /opt/pudrive /runs
WORKDIR /opt/pudrive
COPY --chown=pudrive:pudrive pyproject.toml README.md ./
COPY --chown=pudrive:pudrive sumo_scenario sumo_scenario
COPY --chown=pudrive:pudrive agent agent
COPY --chown=pudrive:pudrive configs configs
USER 1000:1000

# The README's install, in a venv: torch pinned first (CPU build), then the project.
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 MPLBACKEND=Agg
RUN python3 -m venv .venv \
    && .venv/bin/pip install ${TORCH_INDEX_URL:+--extra-index-url "$TORCH_INDEX_URL"} torch==2.13.0 -e .
ENV PATH=/opt/pudrive/.venv/bin:$PATH

VOLUME ["/runs"]
ENTRYPOINT ["pudrive"]
CMD ["study", "configs/study.yaml", "--set", "output=/runs/study"]
