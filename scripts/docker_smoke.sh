#!/usr/bin/env bash
# Build the Dockerfile and run a tiny headless training and evaluation inside the image,
# then check their outputs on the host. This machine has no Docker daemon and no image
# registry, so the image is built the local way (Debian packages: debootstrap, podman,
# buildah; root):
#   debootstrap bookworm -> podman import (the base image) -> buildah bud -> buildah run
#   bash scripts/docker_smoke.sh         # about 5 min the first time (README); WORK=/var/tmp/sda-docker
# The torch wheel comes from the build context (.whl/, ignored by git): inside a build pip
# reaches PyPI but not the PyTorch CPU index. With Docker: docker build -t sda . (README).
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${WORK:-/var/tmp/sda-docker}
BASE=localhost/sda-base:bookworm
IMAGE=localhost/sda:smoke
for tool in debootstrap podman buildah; do
  command -v "$tool" >/dev/null || { echo "docker_smoke: $tool is missing (apt-get install debootstrap podman buildah)" >&2; exit 2; }
done
mkdir -p "$WORK"
t0=$SECONDS
if ! podman image exists "$BASE"; then
  if [ ! -f "$WORK/rootfs.tar" ]; then
    rm -rf "$WORK/rootfs"
    debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates bookworm "$WORK/rootfs" \
      http://deb.debian.org/debian > "$WORK/debootstrap.log"
    tar -C "$WORK/rootfs" -cf "$WORK/rootfs.tar" . && rm -rf "$WORK/rootfs"
  fi
  podman import "$WORK/rootfs.tar" "$BASE" > /dev/null
fi
echo "docker_smoke: base image ready in $((SECONDS - t0)) s"
wheel=$(ls /opt/wheels/torch-2.13.0*.whl 2>/dev/null | head -1 || true)
[ -n "$wheel" ] || { echo "docker_smoke: no CPU torch 2.13.0 wheel under /opt/wheels to build with" >&2; exit 2; }
cp "$wheel" .whl/
wheel=.whl/$(ls .whl | grep '^torch-2.13.0' | head -1)
cert=${PIP_CERT:-/etc/ssl/certs/ca-certificates.crt}
t1=$SECONDS
buildah bud --isolation chroot --pull=never --layers=false -q --build-arg "BASE=$BASE" \
  --build-arg "TORCH=$wheel" \
  --secret "id=pip_cert,src=$cert" -t "$IMAGE" . > "$WORK/build.log"
echo "docker_smoke: image built in $((SECONDS - t1)) s"
out=$(mktemp -d /var/tmp/sda-smoke-out.XXXX)
ctr=$(buildah from --pull=never "$IMAGE")
trap 'buildah rm "$ctr" > /dev/null' EXIT
t2=$SECONDS
chmod 777 "$out"  # the image runs as its user sda
buildah run --isolation chroot -v "$out:/home/sda/outputs" "$ctr" -- sh -c '
  sda-train +exp=traj20 total_frames=4096 checkpoint_every=2048 logger=csv threads=2 hydra.run.dir=outputs/train &&
  sda-eval agent=stage1 "checkpoints=[outputs/train]" episodes=2 num_envs=2 progress=false hydra.run.dir=outputs/eval' \
  > "$WORK/run.log" 2>&1 || { tail -20 "$WORK/run.log"; exit 1; }
echo "docker_smoke: training and evaluation in the image took $((SECONDS - t2)) s"
for f in train/checkpoints/ckpt_000000004096.pt train/csv/scalars/train/loss_objective.csv eval/episodes.csv eval/summary.json; do
  [ -s "$out/$f" ] || { echo "docker_smoke: FAILED, $f is missing from the run's outputs ($out)" >&2; exit 1; }
done
echo "docker_smoke: ok (outputs on the host in $out; logs in $WORK)"
