"""Analysis of the model: equilibria and their stability, Hopf points, periodic orbits,
continuation and bifurcation diagrams."""
