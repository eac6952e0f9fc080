# Headless CPU image: simulator, tests and the main job, no GL needed.
FROM python:3.11-slim
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu
WORKDIR /sda
COPY pyproject.toml README.md ./
COPY sda ./sda
RUN pip install --no-cache-dir --index-url "$TORCH_INDEX" torch==2.13.0 \
 && pip install --no-cache-dir -e '.[test]'
COPY . .
ENV WANDB_MODE=offline
CMD ["python", "train.py"]
