"""The reduced models and their solvers: the paper's ODE model (reduced), its leading order (theory),
the paper's printed formulas (paper_formulas), the general bead model (beads), the 2015
passive-arm swimmer (passive_arm); the periodic-orbit problem they share (periodic), its two
solvers (collocation, shooting) and the one entry point and orbit record (orbit).
"""
