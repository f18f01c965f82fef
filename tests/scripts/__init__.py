"""Tests of the analysis scripts of scripts/ and scenarios/ (run shortened)."""
