"""Tests of bagwec.workflow."""
