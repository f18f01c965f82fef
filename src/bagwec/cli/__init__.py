"""The ``bagwec`` command line (`bagwec.cli.main`), one module per subcommand.

``bagwec.cli.main`` is the module and ``main`` its function; ``from bagwec.cli import main``
gives the function, imported on first use, so that ``python -m bagwec.cli.main`` runs the
module without importing it twice (runpy's warning about a module already in
``sys.modules``). The console script is ``bagwec.cli.main:main``.
"""

__all__ = ["main"]


def __getattr__(name):
    if name == "main":
        from bagwec.cli.main import main as function

        globals()["main"] = function  # over the submodule the import just bound here
        return function
    raise AttributeError(f"module 'bagwec.cli' has no attribute {name!r}")
