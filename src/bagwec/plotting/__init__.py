"""Layer 8, plotting: every figure, written through `bagwec.plotting.save.save_figure`.
"""
