"""``python -m sda.eval``: the evaluation command (``sda.eval.cli``)."""

from sda.commands import evaluate as main

main()
