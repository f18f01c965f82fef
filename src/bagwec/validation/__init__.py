"""Layer 7, validation: harmonic and spectral analysis of linear vs nonlinear vs FMU runs.
"""
