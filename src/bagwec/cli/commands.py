"""CLI subcommands, one module per command.

Each module ``bagwec/cli/<name>.py`` defines ``register(subparsers)``, which adds its
parser with ``set_defaults(func=...)``; ``func(args)`` returns an exit code or None. The CLI
(`bagwec.cli.main`) imports the modules listed in `COMMANDS`, in this order, and skips those that
do not exist yet.
"""

COMMANDS = ["statics", "trajectory", "hydro", "rao", "fixed_float", "fit", "simulate",
            "export_fmu", "export_ssp", "run", "batch", "scale", "power_matrix", "control"]

__all__ = ["COMMANDS"]
