# Headless image: training and evaluation with no display (depth is ray cast, pictures
# are drawn top-down). The dependencies are installed in a layer of their own, from the
# exact versions of constraints.txt, before the source is copied: editing the source
# rebuilds only the last layers. The runtime image has no test tools and runs as a user.
#   docker build --build-arg TORCH_INDEX=<PyTorch's CPU wheel index> -t sda .   # CPU torch
#   docker build --build-arg TORCH_INDEX=<a CUDA wheel index> -t sda:cuda .      # GPU torch
#   docker run --rm -v $PWD/outputs:/home/sda/outputs sda sda-train +exp=traj20 hydra.run.dir=outputs/run
# Build arguments:
#   BASE         an image with python3.11 and its venv module (a Debian bookworm root file
#                system works: scripts/docker_smoke.sh builds on one)
#   TORCH        the torch requirement, or the path of a torch wheel put in .whl/
#   TORCH_INDEX  an index to take torch from; empty (the default): pip's own index, whose
#                torch is a CUDA build
ARG BASE=python:3.11-slim
FROM ${BASE}
ARG TORCH=torch==2.13.0
ARG TORCH_INDEX=
ENV VIRTUAL_ENV=/venv PATH=/venv/bin:$PATH PYTHONUNBUFFERED=1
RUN python3 -m venv /venv
WORKDIR /opt/sda
COPY pyproject.toml constraints.txt ./
COPY .whl/ ./.whl/
# A secret pip_cert (a CA bundle) is used when given, for networks that re-sign TLS.
RUN --mount=type=secret,id=pip_cert \
    if [ -s /run/secrets/pip_cert ]; then export PIP_CERT=/run/secrets/pip_cert; fi \
 && pip install --no-cache-dir -q ${TORCH_INDEX:+--index-url "$TORCH_INDEX"} -c constraints.txt "$TORCH" \
 && deps=$(python -c "import tomllib; print(' '.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))") \
 && pip install --no-cache-dir -q -c constraints.txt $deps \
 && rm -rf .whl
COPY . .
RUN --mount=type=secret,id=pip_cert \
    if [ -s /run/secrets/pip_cert ]; then export PIP_CERT=/run/secrets/pip_cert; fi \
 && pip install --no-cache-dir -q --no-deps -c constraints.txt . && rm -rf build .whl
RUN useradd --create-home sda
USER sda
WORKDIR /home/sda
CMD ["sda-train"]
