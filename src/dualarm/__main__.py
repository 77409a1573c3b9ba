"""``python -m dualarm``: the same Hydra app as the ``dualarm`` command."""

from dualarm.cli import console_main

if __name__ == "__main__":
    console_main()
