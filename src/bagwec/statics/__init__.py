"""Layer 2, statics: the tendon-chain equilibrium, the S trajectory and its equilibria,
the paper's own method (a check), and the calibration of the unknown dimensions.
"""
