"""Tests of bagwec.frequency."""
