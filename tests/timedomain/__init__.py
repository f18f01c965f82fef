"""Tests of bagwec.timedomain."""
