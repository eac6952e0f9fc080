"""Evaluation from a checkout: ``python evaluate.py agent=stage1 checkpoints=[RUN_DIR]``.
The same command as ``sda-eval`` and ``python -m sda.eval`` (``sda/eval/__main__.py``)."""

from sda.eval.__main__ import main

if __name__ == "__main__":
    main()
