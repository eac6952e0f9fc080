"""``sda-eval`` and ``python -m sda.eval``: the evaluation command (``sda.eval.cli``); its
``--help`` is answered without importing it (``sda.commands``)."""

from sda.commands import run_command


def main() -> None:
    run_command("evaluate", "sda.eval.cli")


if __name__ == "__main__":
    main()
