"""Tests of bagwec.fmu."""
