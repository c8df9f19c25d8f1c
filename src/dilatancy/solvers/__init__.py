"""Numerics only, independent of the model: the declaration of a boundary-value problem
(:mod:`~dilatancy.solvers.problem`), Chebyshev primitives (:mod:`~dilatancy.solvers.spectral`)
and collocation with Newton's method (:mod:`~dilatancy.solvers.collocation`)."""
