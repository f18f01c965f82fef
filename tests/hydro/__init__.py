"""Tests of bagwec.hydro."""
