"""``sda-eval`` and ``python -m sda.eval``: the evaluation command (``sda.eval.cli``), whose
``--help`` is answered without importing it (``sda.commands``)."""

from sda.commands import print_help


def main() -> None:
    if not print_help("evaluate"):
        from sda.eval.cli import main as run
        run()


if __name__ == "__main__":
    main()
