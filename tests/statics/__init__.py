"""Tests of bagwec.statics."""
