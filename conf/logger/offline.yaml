# CSV and wandb in offline mode (LoggerConfig's defaults, sda/config.py): no account or network needed.
