"""This repository's own experiments, above the ``sda`` library: the paper tables'
specifications (``paper_tables``), the main comparisons' tables over seeds (``main_table``:
Habitat's task and the calibrated study), the registry of the policies the repository
commits (``zoo``) and the README blocks those write (``readme``). Nothing in ``sda``
imports this package; it is not part of the installed wheel."""
