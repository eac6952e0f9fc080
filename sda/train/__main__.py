"""``sda-train`` and ``python -m sda.train``: the training command (``sda.train.cli``); its
``--help`` is answered without importing it (``sda.commands``)."""

from sda.commands import run_command


def main() -> None:
    run_command("config", "sda.train.cli")


if __name__ == "__main__":
    main()
