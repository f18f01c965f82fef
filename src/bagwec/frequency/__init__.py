"""Layer 4, frequency domain: the linear model Y x = F (paper section 2b), its RAOs,
power and capture width, and the bounds they are judged against.
"""
