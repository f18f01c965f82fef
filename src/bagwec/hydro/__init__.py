"""Layer 3, hydrodynamics: axisymmetric meshes, BEM basis modes, the Capytaine database
(cache and shipped reference databases in ``hydro/data``), the dispersion relation.
"""
