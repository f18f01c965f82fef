"""Layer 5, time domain: the radiation state space (Cummins), waves and excitation
tables, the nonlinear CasADi model, its linearisation, C code generation and CVODES runs.
"""
