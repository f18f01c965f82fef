"""Tests of bagwec, one folder per subpackage, one file per module (see conftest.py)."""
