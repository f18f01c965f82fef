"""The ``bagwec`` command line (`bagwec.cli.main`), one module per subcommand."""

from bagwec.cli.main import main

__all__ = ["main"]
