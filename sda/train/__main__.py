"""``sda-train`` and ``python -m sda.train``: the training command (``sda.train.cli``), whose
``--help`` is answered without importing it (``sda.commands``)."""

from sda.commands import print_help


def main() -> None:
    if not print_help("config"):
        from sda.train.cli import main as run
        run()


if __name__ == "__main__":
    main()
