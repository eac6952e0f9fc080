"""``python -m sda.train``: the training command (``sda.train.cli``)."""

from sda.train.cli import main

main()
