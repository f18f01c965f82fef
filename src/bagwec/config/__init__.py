"""Layer 1, configuration: device and case dataclasses, scenario files, [sea]/[run]
settings, the sea defaults, cache paths and the JSON policy. Imports nothing of bagwec.
"""
