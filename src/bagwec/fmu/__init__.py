"""Layer 6, FMU: the FMI 2.0 / 3.0 export of the nonlinear model (CasADi C + the C sources
in ``fmu/c``), its variables and modelDescription.xml.
"""
