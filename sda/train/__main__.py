"""``python -m sda.train``: the training command (``sda.train.cli``)."""

from sda.commands import train as main

main()
