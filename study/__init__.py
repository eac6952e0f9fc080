"""This repository's own experiments, above the ``sda`` library: the paper tables'
specifications (``paper_tables``), the study's main table over seeds (``main_table``) and
the registry of the policies the repository commits (``zoo``). Nothing in ``sda`` imports
this package; it is not part of the installed wheel."""
