"""Tests of bagwec.config."""
