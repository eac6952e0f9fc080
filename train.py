"""Training from a checkout: ``python train.py +exp=traj20`` trains SDA stage 1, and
``python train.py +exp=traj20 stage=2 stage1_checkpoint=RUN_DIR`` its adapter. The same
command as ``sda-train`` and ``python -m sda.train`` (``sda/train/__main__.py``)."""

from sda.train.__main__ import main

if __name__ == "__main__":
    main()
