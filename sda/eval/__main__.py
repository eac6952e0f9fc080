"""``python -m sda.eval``: the evaluation command (``sda.eval.cli``)."""

from sda.eval.cli import main

main()
