"""Tests of bagwec.cli."""
